// Scene::PlanNext: the next-best-view policies on the scene's field and mesh.
#include <cmath>
#include <limits>

#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/scene/scene.h"

namespace ngf::scene {

const char* PlanPolicyName(PlanPolicy policy) {
  return policy == PlanPolicy::kRandom ? "random" : "graspness_inconsistency";
}

absl::StatusOr<PlanPolicy> ParsePlanPolicy(const std::string& name) {
  if (name == "graspness_inconsistency") return PlanPolicy::kGraspnessInconsistency;
  if (name == "random") return PlanPolicy::kRandom;
  return InvalidArgument("policy must be graspness_inconsistency or random, got '", name, "'");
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
  return absl::OkStatus();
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

}  // namespace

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
  PlanResult result;
  Rng rng(options.seed);
  for (const planning::CandidateView& c : candidates) {
    ScoredCandidate s;
    s.view = c;
    if (options.policy == PlanPolicy::kRandom) {
      s.gain = rng.Uniform();
      result.candidates.push_back(s);
      continue;
    }
    Timer t_render;
    const bool near_surface =
        options.render == PlanRender::kNearSurface && mapper_->surface_guide() != nullptr;
    NGF_ASSIGN_OR_RETURN(
        mapping::RenderedView view,
        near_surface
            ? mapper_->RenderNearSurface(Kd, c.T_W_C, options.band_samples, options.front_samples)
            : mapper_->Render(Kd, c.T_W_C));
    s.render_ms = t_render.ElapsedMs();
    Timer t_model;
    RgbdFrame pseudo;
    pseudo.intrinsics = Kd;
    pseudo.T_W_C = c.T_W_C;
    pseudo.depth_m = std::move(view.surface_depth_m);
    auto g = model_->Predict(pseudo);
    if (!g.ok()) return Annotate(g.status(), absl::StrCat("graspness model ", model_->name()));
    s.model_ms = t_model.ElapsedMs();
    NGF_ASSIGN_OR_RETURN(
        s.gain, planning::GraspnessInconsistency(pseudo.depth_m, view.graspness, *g,
                                                 options.gain_form, options.graspness_threshold));
    result.render_ms += s.render_ms;
    result.model_ms += s.model_ms;
    result.candidates.push_back(std::move(s));
  }
  result.choice = Choose(result.candidates);
  result.total_ms = total.ElapsedMs();
  return result;
}

}  // namespace ngf::scene
