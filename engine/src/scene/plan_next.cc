// Scene::PlanNext: the next-best-view policies on the scene's field and mesh.
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "absl/strings/str_cat.h"
#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/mapping/keyframes.h"
#include "ngf/planning/rear_side_gain.h"
#include "ngf/scene/scene.h"
#include "scene/plan_baselines.h"

namespace ngf::scene {

const char* PlanPolicyName(PlanPolicy policy) {
  switch (policy) {
    case PlanPolicy::kGraspnessInconsistency:
      return "graspness_inconsistency";
    case PlanPolicy::kRandom:
      return "random";
    case PlanPolicy::kCloseLoop:
      return "close_loop";
    case PlanPolicy::kAffordance:
      return "affordance";
    case PlanPolicy::kActiveNerf:
      return "activenerf";
    case PlanPolicy::kWeightEntropy:
      return "weight_entropy";
  }
  return "?";
}

absl::StatusOr<PlanPolicy> ParsePlanPolicy(const std::string& name) {
  for (PlanPolicy p : kAllPlanPolicies) {
    if (name == PlanPolicyName(p)) return p;
  }
  return InvalidArgument(
      "policy must be graspness_inconsistency, random, close_loop, affordance, activenerf or "
      "weight_entropy, got '",
      name, "'");
}

const char* PlanRenderName(PlanRender render) {
  switch (render) {
    case PlanRender::kNearSurface:
      return "near-surface";
    case PlanRender::kFull:
      return "full";
    case PlanRender::kDense:
      return "dense";
    case PlanRender::kSurface:
      return "surface";
  }
  return "?";
}

absl::StatusOr<PlanRender> ParsePlanRender(const std::string& name) {
  for (PlanRender r :
       {PlanRender::kNearSurface, PlanRender::kFull, PlanRender::kDense, PlanRender::kSurface}) {
    if (name == PlanRenderName(r)) return r;
  }
  return InvalidArgument("render must be near-surface, full, dense or surface, got '", name, "'");
}

absl::Status StopRule::Validate() const {
  if (min_grasps < 0 || min_grasps > 100000) {
    return InvalidArgument("StopRule.min_grasps = ", min_grasps, " is outside [0, 100000]");
  }
  if (!std::isfinite(min_grasp_score) || !std::isfinite(min_gain) || min_gain < 0) {
    return InvalidArgument("StopRule: min_grasp_score = ", min_grasp_score,
                           " and min_gain = ", min_gain, " must be finite, min_gain ≥ 0");
  }
  return absl::OkStatus();
}

absl::Status PlanOptions::Validate() const {
  if (downsample < 1 || downsample > 32) {
    return InvalidArgument("PlanOptions.downsample = ", downsample, " is outside [1, 32]");
  }
  if (band_samples < 2 || front_samples < 0 || band_samples + front_samples > 64) {
    return InvalidArgument("PlanOptions: band_samples = ", band_samples,
                           " and front_samples = ", front_samples,
                           " (band ≥ 2, front ≥ 0, at most 64 in all)");
  }
  if (!(graspness_threshold >= 0 && graspness_threshold < 1)) {
    return InvalidArgument("PlanOptions.graspness_threshold = ", graspness_threshold,
                           " is outside [0, 1)");
  }
  if (!(close_loop_voxel_m >= 0.002f && close_loop_voxel_m <= 0.1f)) {
    return InvalidArgument("PlanOptions.close_loop_voxel_m = ", close_loop_voxel_m,
                           " is outside [0.002, 0.1]");
  }
  if (model_upsample < 1 || model_upsample > 8) {
    return InvalidArgument("PlanOptions.model_upsample = ", model_upsample, " is outside [1, 8]");
  }
  if (affordance_points < 1 || affordance_points > 100000) {
    return InvalidArgument("PlanOptions.affordance_points = ", affordance_points,
                           " is outside [1, 100000]");
  }
  NGF_RETURN_IF_ERROR(detection.Validate());
  return stop.Validate();
}

namespace {

// The index with the highest gain, the lowest on ties, skipping NaN; −1 when none.
int Choose(const std::vector<ScoredCandidate>& scored) {
  int best = -1;
  double largest = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < scored.size(); ++i) {
    if (scored[i].gain > largest) {  // false for NaN
      largest = scored[i].gain;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// Mean of `values` over the pixels where `weight_sum` > 0; NaN when there is none.
double MeanOverRendered(const FloatImage& values, const FloatImage& weight_sum) {
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < values.vector().size(); ++i) {
    if (weight_sum.vector()[i] > 0) {
      sum += values.vector()[i];
      ++n;
    }
  }
  return n == 0 ? std::numeric_limits<double>::quiet_NaN() : sum / n;
}

// The model on `frame` seen by a camera with `factor`× the pixels (each depth pixel repeated
// factor × factor times, the intrinsics scaled with pixel centres kept), its output averaged
// back over each block: the network sees objects at the scale it was trained at.
absl::StatusOr<FloatImage> PredictUpsampled(const graspness::GraspnessModel& model,
                                            const RgbdFrame& frame, int factor) {
  if (factor == 1) return model.Predict(frame);
  const CameraIntrinsics& K = frame.intrinsics;
  RgbdFrame big;
  big.T_W_C = frame.T_W_C;
  big.intrinsics = K;
  big.intrinsics.width = K.width * factor;
  big.intrinsics.height = K.height * factor;
  big.intrinsics.fx = K.fx * factor;
  big.intrinsics.fy = K.fy * factor;
  big.intrinsics.cx = (K.cx + 0.5) * factor - 0.5;
  big.intrinsics.cy = (K.cy + 0.5) * factor - 0.5;
  big.depth_m = DepthImage(big.intrinsics.width, big.intrinsics.height, 1, 0.0f);
  for (int v = 0; v < big.intrinsics.height; ++v) {
    for (int u = 0; u < big.intrinsics.width; ++u) {
      big.depth_m.at(u, v) = frame.depth_m.at(u / factor, v / factor);
    }
  }
  NGF_ASSIGN_OR_RETURN(const FloatImage g, model.Predict(big));
  FloatImage out(K.width, K.height, 1, 0.0f);
  const float norm = 1.0f / static_cast<float>(factor * factor);
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      float sum = 0;
      for (int b = 0; b < factor; ++b) {
        for (int a = 0; a < factor; ++a) sum += g.at(u * factor + a, v * factor + b);
      }
      out.at(u, v) = sum * norm;
    }
  }
  return out;
}

bool NeedsMesh(PlanPolicy p) {
  return p == PlanPolicy::kAffordance || p == PlanPolicy::kActiveNerf ||
         p == PlanPolicy::kWeightEntropy;
}

}  // namespace

absl::StatusOr<double> Scene::RenderedViewGain(const CameraIntrinsics& Kd, const SE3& T_W_C,
                                               const PlanOptions& options,
                                               ScoredCandidate* s) const {
  Timer t_render;
  mapping::RenderedView view;
  mapping::NearSurfaceOptions ns;
  ns.band = options.band_samples;
  ns.front_samples = options.front_samples;
  if (options.policy == PlanPolicy::kGraspnessInconsistency) {
    const bool has_mesh = mapper_->surface_guide() != nullptr;
    PlanRender render = options.render;
    if ((render == PlanRender::kNearSurface || render == PlanRender::kSurface) && !has_mesh) {
      render = PlanRender::kDense;
    }
    switch (render) {
      case PlanRender::kSurface: {
        NGF_ASSIGN_OR_RETURN(view, mapper_->RenderSurfaceHits(Kd, T_W_C));
        break;
      }
      case PlanRender::kNearSurface: {
        NGF_ASSIGN_OR_RETURN(view, mapper_->RenderNearSurface(Kd, T_W_C, ns));
        break;
      }
      case PlanRender::kFull: {
        NGF_ASSIGN_OR_RETURN(view, mapper_->Render(Kd, T_W_C));
        break;
      }
      case PlanRender::kDense: {
        NGF_ASSIGN_OR_RETURN(view, mapper_->RenderDense(Kd, T_W_C));
        break;
      }
    }
    s->render_ms = t_render.ElapsedMs();
    Timer t_model;
    RgbdFrame pseudo;
    pseudo.intrinsics = Kd;
    pseudo.T_W_C = T_W_C;
    pseudo.depth_m = std::move(view.surface_depth_m);
    // No surface in front of the camera (a crossing behind it) is no pseudo-depth.
    for (float& d : pseudo.depth_m.vector()) d = d > 0 ? d : 0.0f;
    auto g = PredictUpsampled(*model_, pseudo, options.model_upsample);
    if (!g.ok()) return Annotate(g.status(), absl::StrCat("graspness model ", model_->name()));
    s->model_ms = t_model.ElapsedMs();
    return planning::GraspnessInconsistency(pseudo.depth_m, view.graspness, *g, options.gain_form,
                                            options.graspness_threshold);
  }
  // kActiveNerf, kWeightEntropy: statistics of the near-surface render's ray weights.
  std::unique_ptr<mapping::ObservationCounter> observed;
  if (options.policy == PlanPolicy::kWeightEntropy) {
    ns.weight_entropy = true;
  } else {
    observed = std::make_unique<mapping::ObservationCounter>(mapper_->keyframes(),
                                                             mapper_->config().truncation_m);
    ns.prior_variance = [&observed](absl::Span<const Vec3f> pts, absl::Span<float> variance) {
      for (size_t i = 0; i < pts.size(); ++i) {
        variance[i] =
            internal::kActiveNerfBetaMin + 1.0f / (1.0f + observed->Count(pts[i].cast<double>()));
      }
    };
  }
  NGF_ASSIGN_OR_RETURN(view, mapper_->RenderNearSurface(Kd, T_W_C, ns));
  s->render_ms = t_render.ElapsedMs();
  if (options.policy == PlanPolicy::kWeightEntropy) {
    return MeanOverRendered(view.weight_entropy, view.weight_sum);
  }
  double sum = 0;
  bool any = false;
  for (size_t i = 0; i < view.variance_reduction.vector().size(); ++i) {
    sum += view.variance_reduction.vector()[i];
    any = any || view.weight_sum.vector()[i] > 0;
  }
  return any ? sum / static_cast<double>(view.variance_reduction.vector().size())
             : std::numeric_limits<double>::quiet_NaN();
}

absl::StatusOr<PlanResult> Scene::PlanNext(const CameraIntrinsics& K,
                                           absl::Span<const planning::CandidateView> candidates,
                                           const PlanOptions& options) const {
  Timer total;
  NGF_RETURN_IF_ERROR(options.Validate());
  NGF_RETURN_IF_ERROR(planning::ValidateCandidates(candidates));
  NGF_ASSIGN_OR_RETURN(const CameraIntrinsics Kd, K.Downsampled(options.downsample));
  if (options.policy == PlanPolicy::kGraspnessInconsistency && model_ == nullptr) {
    return FailedPrecondition("the graspness_inconsistency policy needs a graspness model");
  }
  std::shared_ptr<const TriangleMesh> current_mesh;
  std::shared_ptr<const geometry::RayScene> rays;
  {
    std::lock_guard<std::mutex> lock(mesh_mu_);
    current_mesh = mesh_;
    rays = ray_scene_.Get();
  }
  if (NeedsMesh(options.policy) && (current_mesh == nullptr || current_mesh->num_faces() == 0 ||
                                    mapper_->surface_guide() == nullptr)) {
    return FailedPrecondition("the ", PlanPolicyName(options.policy),
                              " policy needs the scene's mesh (observe a view first)");
  }
  PlanResult result;
  // Once per plan: the policy's state.
  Timer t_prepare;
  planning::VoxelTsdf grid;
  std::optional<internal::AffordanceScorer> affordance;
  if (!candidates.empty() && options.policy == PlanPolicy::kCloseLoop) {
    NGF_ASSIGN_OR_RETURN(grid, internal::BuildObservedTsdf(*mapper_, options.close_loop_voxel_m));
  }
  if (!candidates.empty() && options.policy == PlanPolicy::kAffordance) {
    NGF_ASSIGN_OR_RETURN(affordance, internal::AffordanceScorer::Create(
                                         current_mesh, rays, options.detection.seeds.threshold,
                                         options.affordance_points));
  }
  result.prepare_ms = t_prepare.ElapsedMs();
  Rng rng(options.seed);
  for (const planning::CandidateView& c : candidates) {
    ScoredCandidate s;
    s.view = c;
    if (!result.interrupted && options.interrupt && options.interrupt(result.scored)) {
      result.interrupted = true;
    }
    if (result.interrupted) {
      s.gain = std::numeric_limits<double>::quiet_NaN();
      result.candidates.push_back(std::move(s));
      continue;
    }
    ++result.scored;
    Timer t_score;
    switch (options.policy) {
      case PlanPolicy::kRandom:
        s.gain = rng.Uniform();
        break;
      case PlanPolicy::kCloseLoop: {
        NGF_ASSIGN_OR_RETURN(s.gain, planning::RearSideGain(grid, Kd, c.T_W_C));
        s.render_ms = t_score.ElapsedMs();
        break;
      }
      case PlanPolicy::kAffordance:
        s.gain = affordance->Score(c.T_W_C);
        s.render_ms = t_score.ElapsedMs();
        break;
      case PlanPolicy::kGraspnessInconsistency:
      case PlanPolicy::kActiveNerf:
      case PlanPolicy::kWeightEntropy: {
        NGF_ASSIGN_OR_RETURN(s.gain, RenderedViewGain(Kd, c.T_W_C, options, &s));
        break;
      }
    }
    result.render_ms += s.render_ms;
    result.model_ms += s.model_ms;
    result.candidates.push_back(std::move(s));
  }
  result.choice = Choose(result.candidates);
  if (!result.interrupted && options.interrupt && options.interrupt(result.scored)) {
    result.interrupted = true;
  }
  if (!result.interrupted) NGF_RETURN_IF_ERROR(ApplyStopRule(options, &result));
  result.total_ms = total.ElapsedMs();
  return result;
}

absl::Status Scene::ApplyStopRule(const PlanOptions& options, PlanResult* result) const {
  const StopRule& rule = options.stop;
  const std::shared_ptr<const TriangleMesh> current = mesh();
  if (rule.min_grasps > 0 && current != nullptr && current->num_faces() > 0) {
    Timer t;
    NGF_ASSIGN_OR_RETURN(const grasp::GraspGroup grasps, Detect(options.detection));
    result->detect_ms = t.ElapsedMs();
    result->good_grasps = 0;
    for (const grasp::Grasp& g : grasps) {
      if (g.score >= rule.min_grasp_score) ++result->good_grasps;
    }
    if (result->good_grasps >= rule.min_grasps) {
      result->stop = true;
      result->stop_reason =
          absl::StrCat(result->good_grasps, " grasps score ≥ ", rule.min_grasp_score);
      return absl::OkStatus();
    }
  }
  if (rule.min_gain > 0) {
    const ScoredCandidate* best = result->chosen();
    if (best == nullptr) {
      result->stop = true;
      result->stop_reason = "no candidate with a gain";
    } else if (best->gain < rule.min_gain) {
      result->stop = true;
      result->stop_reason = absl::StrCat("best gain ", best->gain, " < ", rule.min_gain);
    }
  }
  return absl::OkStatus();
}

}  // namespace ngf::scene
