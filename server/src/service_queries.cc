// The reader calls: PlanNext, Detect, RenderView, ExportMesh (each under its scene's reader
// lock, so it sees the field and mesh of one Observe).
#include <algorithm>

#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/ply.h"
#include "ngf/planning/candidates.h"
#include "ngf/sim/perception_space.h"
#include "service.h"
#include "service_common.h"

namespace ngf::server {

namespace {

constexpr int kMaxCandidates = 4096;

absl::StatusOr<scene::PlanRender> RenderFrom(v1::PlanRender r) {
  switch (r) {
    case v1::PLAN_RENDER_UNSPECIFIED:
    case v1::PLAN_RENDER_NEAR_SURFACE:
      return scene::PlanRender::kNearSurface;
    case v1::PLAN_RENDER_SURFACE:
      return scene::PlanRender::kSurface;
    case v1::PLAN_RENDER_DENSE:
      return scene::PlanRender::kDense;
    case v1::PLAN_RENDER_FULL:
      return scene::PlanRender::kFull;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("plan_next.options.render: unknown render ", static_cast<int>(r)));
  }
}

absl::StatusOr<scene::PlanPolicy> PolicyFrom(v1::Policy p) {
  switch (p) {
    case v1::POLICY_UNSPECIFIED:
    case v1::POLICY_GRASPNESS_INCONSISTENCY:
      return scene::PlanPolicy::kGraspnessInconsistency;
    case v1::POLICY_RANDOM:
      return scene::PlanPolicy::kRandom;
    case v1::POLICY_CLOSE_LOOP:
      return scene::PlanPolicy::kCloseLoop;
    case v1::POLICY_AFFORDANCE:
      return scene::PlanPolicy::kAffordance;
    case v1::POLICY_ACTIVENERF:
      return scene::PlanPolicy::kActiveNerf;
    case v1::POLICY_WEIGHT_ENTROPY:
      return scene::PlanPolicy::kWeightEntropy;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("plan_next.policy: unknown policy ", static_cast<int>(p)));
  }
}

absl::StatusOr<std::vector<planning::CandidateView>> ListCandidates(const v1::CandidateList& l) {
  if (l.t_w_c_size() > kMaxCandidates) {
    return absl::InvalidArgumentError(absl::StrCat("plan_next.list.T_W_C: ", l.t_w_c_size(),
                                                   " candidates, at most ", kMaxCandidates));
  }
  std::vector<planning::CandidateView> out(l.t_w_c_size());
  for (int i = 0; i < l.t_w_c_size(); ++i) {
    NGF_ASSIGN_OR_RETURN(out[i].T_W_C,
                         FromProto(l.t_w_c(i), absl::StrCat("plan_next.list.T_W_C[", i, "]")));
  }
  return out;
}

absl::StatusOr<std::vector<planning::CandidateView>> CapCandidatesFrom(const v1::CapGenerator& g) {
  if (!g.has_current_t_w_c()) {
    return absl::InvalidArgumentError("plan_next.cap.current_T_W_C: missing");
  }
  NGF_ASSIGN_OR_RETURN(const SE3 current,
                       FromProto(g.current_t_w_c(), "plan_next.cap.current_T_W_C"));
  planning::CapOptions o;
  o.center_W = Vec3d(g.center_x(), g.center_y(), g.center_z());
  if (g.step_m() != 0) o.step_m = g.step_m();
  if (g.count() != 0) o.count = static_cast<int>(std::min<uint32_t>(g.count(), kMaxCandidates + 1));
  o.min_elevation_rad = g.min_elevation_rad();
  if (g.has_reachable_centers()) {
    NGF_ASSIGN_OR_RETURN(const Bounds3f b,
                         FromProto(g.reachable_centers(), "plan_next.cap.reachable_centers"));
    o.reachable_centers = Bounds3d(b.min.cast<double>(), b.max.cast<double>());
  }
  auto c = planning::CapCandidates(current, o);
  if (!c.ok())
    return absl::InvalidArgumentError(absl::StrCat("plan_next.cap: ", c.status().message()));
  return c;
}

absl::StatusOr<std::vector<planning::CandidateView>> RingCandidatesFrom(
    const v1::RingGenerator& g) {
  static const absl::StatusOr<sim::PerceptionSpace> space = sim::PerceptionSpace::Create();
  NGF_RETURN_IF_ERROR(space.status());
  const int n = space->size();
  const auto check = [n](uint32_t v, const std::string& field) -> absl::Status {
    if (v >= static_cast<uint32_t>(n)) {
      return absl::InvalidArgumentError(absl::StrCat(field, ": view ", v, " not in [0, ", n, ")"));
    }
    return absl::OkStatus();
  };
  NGF_RETURN_IF_ERROR(check(g.current_view(), "plan_next.ring.current_view"));
  if (g.visited_size() > n) {
    return absl::InvalidArgumentError(
        absl::StrCat("plan_next.ring.visited: ", g.visited_size(), " views, at most ", n));
  }
  std::vector<int> visited = {static_cast<int>(g.current_view())};
  for (int i = 0; i < g.visited_size(); ++i) {
    NGF_RETURN_IF_ERROR(check(g.visited(i), absl::StrCat("plan_next.ring.visited[", i, "]")));
    visited.push_back(static_cast<int>(g.visited(i)));
  }
  planning::RingOptions o;
  if (g.step_m() != 0) o.step_m = g.step_m();
  if (g.tolerance_m() != 0) o.tolerance_m = g.tolerance_m();
  auto c = planning::RingCandidates(space->poses(), space->pose(g.current_view()), visited, o);
  if (!c.ok())
    return absl::InvalidArgumentError(absl::StrCat("plan_next.ring: ", c.status().message()));
  return c;
}

absl::StatusOr<scene::PlanOptions> PlanOptionsFrom(const v1::PlanNextRequest& req) {
  scene::PlanOptions o;
  NGF_ASSIGN_OR_RETURN(o.policy, PolicyFrom(req.policy()));
  const v1::PlanOptions& p = req.options();
  if (p.downsample() != 0)
    o.downsample = static_cast<int>(std::min<uint32_t>(p.downsample(), 1000));
  o.seed = p.seed();
  NGF_ASSIGN_OR_RETURN(o.render, RenderFrom(p.render()));
  o.stop.min_grasps = static_cast<int>(std::min<uint32_t>(p.stop_min_grasps(), 1 << 20));
  if (p.stop_min_grasp_score() != 0) o.stop.min_grasp_score = p.stop_min_grasp_score();
  o.stop.min_gain = p.stop_min_gain();
  if (!std::isfinite(p.budget_ms()) || p.budget_ms() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("plan_next.options.budget_ms: ", p.budget_ms(), " must be finite and >= 0"));
  }
  if (auto s = o.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("plan_next.options: ", s.message()));
  }
  return o;
}

absl::StatusOr<CameraIntrinsics> IntrinsicsFor(const SceneEntry& e, bool has,
                                               const v1::Intrinsics& k, const std::string& field,
                                               const FrameLimits& limits) {
  if (has) return FromProto(k, field, limits);
  if (e.default_intrinsics) return *e.default_intrinsics;
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": missing, and scene '", e.id, "' has no default intrinsics"));
}

}  // namespace

absl::Status NgfService::DoPlanNext(grpc::CallbackServerContext* ctx,
                                    const v1::PlanNextRequest& req, v1::PlanNextReply* rep) {
  const auto start = std::chrono::steady_clock::now();
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Get(req.scene_id()));
  NGF_ASSIGN_OR_RETURN(const CameraIntrinsics K,
                       IntrinsicsFor(*entry, req.has_intrinsics(), req.intrinsics(),
                                     "plan_next.intrinsics", s_->limits()));
  NGF_ASSIGN_OR_RETURN(const scene::PlanOptions options, PlanOptionsFrom(req));
  std::vector<planning::CandidateView> candidates;
  absl::StatusOr<std::vector<planning::CandidateView>> generated;
  switch (req.candidates_case()) {
    case v1::PlanNextRequest::kList:
      generated = ListCandidates(req.list());
      break;
    case v1::PlanNextRequest::kCap:
      generated = CapCandidatesFrom(req.cap());
      break;
    case v1::PlanNextRequest::kRing:
      generated = RingCandidatesFrom(req.ring());
      break;
    case v1::PlanNextRequest::CANDIDATES_NOT_SET:
      generated = absl::InvalidArgumentError("plan_next.candidates: give list, cap or ring");
      break;
  }
  NGF_ASSIGN_OR_RETURN(candidates, std::move(generated));
  std::shared_lock<std::shared_timed_mutex> lock(entry->mu, std::defer_lock);
  NGF_RETURN_IF_ERROR(LockForCall(ctx, lock, entry->id));
  rep->set_queue_ms(MsSince(start));
  // The budget and the deadline: stop before a candidate that would end past either (judged by
  // the slowest candidate so far); cancellation stops at once.
  using SteadyClock = std::chrono::steady_clock;
  const auto budget_end =
      req.options().budget_ms() > 0
          ? start + std::chrono::microseconds(static_cast<int64_t>(req.options().budget_ms() * 1e3))
          : SteadyClock::time_point::max();
  const auto deadline = ctx->deadline();
  auto last = SteadyClock::now();
  SteadyClock::duration slowest{0};
  bool cancelled = false;
  scene::PlanOptions timed = options;
  timed.interrupt = [&](int scored) {
    if (ctx->IsCancelled()) return cancelled = true;
    const auto now = SteadyClock::now();
    if (scored > 0) slowest = std::max(slowest, now - last);
    last = now;
    if (scored == 0) return false;
    const auto slowest_us = std::chrono::duration_cast<std::chrono::microseconds>(slowest);
    return (budget_end - now) < slowest || std::chrono::system_clock::now() + slowest_us > deadline;
  };
  NGF_ASSIGN_OR_RETURN(const scene::PlanResult r, entry->scene->PlanNext(K, candidates, timed));
  if (cancelled) return absl::CancelledError("plan_next: cancelled by the client");
  rep->set_interrupted(r.interrupted);
  rep->set_scored(static_cast<uint32_t>(r.scored));
  for (const scene::ScoredCandidate& c : r.candidates) {
    v1::ScoredCandidate* out = rep->add_candidates();
    ToProto(c.view.T_W_C, out->mutable_t_w_c());
    out->set_has_gain(std::isfinite(c.gain));
    out->set_gain(std::isfinite(c.gain) ? c.gain : 0);
    out->set_view_index(c.view.view_index);
  }
  rep->set_choice(r.choice);
  rep->set_stop(r.stop);
  rep->set_good_grasps(r.good_grasps);
  rep->set_stop_reason(r.stop_reason);
  rep->set_prepare_ms(r.prepare_ms);
  rep->set_render_ms(r.render_ms);
  rep->set_model_ms(r.model_ms);
  rep->set_detect_ms(r.detect_ms);
  rep->set_total_ms(r.total_ms);
  rep->set_scene_version(static_cast<uint64_t>(entry->scene->num_views()));
  return absl::OkStatus();
}

absl::Status NgfService::DoDetect(grpc::CallbackServerContext* ctx, const v1::DetectRequest& req,
                                  v1::DetectReply* rep) {
  const auto start = std::chrono::steady_clock::now();
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Get(req.scene_id()));
  grasp::DetectionConfig config;
  const v1::DetectOptions& o = req.options();
  if (o.graspness_threshold() != 0)
    config.seeds.threshold = static_cast<float>(o.graspness_threshold());
  if (o.seeds() != 0)
    config.seeds.max_seeds = static_cast<int>(std::min<uint32_t>(o.seeds(), 1 << 24));
  if (auto s = config.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("detect.options: ", s.message()));
  }
  SE3 T_C_W;
  if (req.frame() == v1::GRASP_FRAME_CAMERA) {
    if (!req.has_t_w_c())
      return absl::InvalidArgumentError("detect.T_W_C: missing for GRASP_FRAME_CAMERA");
    NGF_ASSIGN_OR_RETURN(const SE3 T_W_C, FromProto(req.t_w_c(), "detect.T_W_C"));
    T_C_W = T_W_C.inverse();
  } else if (req.frame() != v1::GRASP_FRAME_TABLE && req.frame() != v1::GRASP_FRAME_UNSPECIFIED) {
    return absl::InvalidArgumentError(
        absl::StrCat("detect.frame: unknown frame ", static_cast<int>(req.frame())));
  }
  std::shared_lock<std::shared_timed_mutex> lock(entry->mu, std::defer_lock);
  NGF_RETURN_IF_ERROR(LockForCall(ctx, lock, entry->id));
  rep->set_queue_ms(MsSince(start));
  grasp::DetectionStats stats;
  NGF_ASSIGN_OR_RETURN(grasp::GraspGroup grasps, entry->scene->Detect(config, &stats));
  rep->set_scene_version(static_cast<uint64_t>(entry->scene->num_views()));
  lock.unlock();
  if (req.frame() == v1::GRASP_FRAME_CAMERA) grasps = grasps.Transformed(T_C_W);
  const size_t n =
      o.max_grasps() == 0 ? grasps.size() : std::min<size_t>(grasps.size(), o.max_grasps());
  for (size_t i = 0; i < n; ++i) ToProto(grasps[i], rep->add_grasps());
  rep->set_seeds(static_cast<uint32_t>(stats.detect.seeds));
  rep->set_total_ms(stats.total_ms);
  return absl::OkStatus();
}

absl::Status NgfService::DoRenderView(grpc::CallbackServerContext* ctx,
                                      const v1::RenderViewRequest& req, v1::RenderViewReply* rep) {
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Get(req.scene_id()));
  NGF_ASSIGN_OR_RETURN(const CameraIntrinsics K,
                       IntrinsicsFor(*entry, req.has_intrinsics(), req.intrinsics(),
                                     "render_view.intrinsics", s_->limits()));
  if (!req.has_t_w_c()) return absl::InvalidArgumentError("render_view.T_W_C: missing");
  NGF_ASSIGN_OR_RETURN(const SE3 T_W_C, FromProto(req.t_w_c(), "render_view.T_W_C"));
  const uint32_t ds = req.downsample() == 0 ? 1 : req.downsample();
  if (ds > 32) {
    return absl::InvalidArgumentError(
        absl::StrCat("render_view.downsample: ", req.downsample(), " not in [1, 32]"));
  }
  NGF_ASSIGN_OR_RETURN(const CameraIntrinsics Kd, K.Downsampled(static_cast<int>(ds)));
  std::shared_lock<std::shared_timed_mutex> lock(entry->mu, std::defer_lock);
  NGF_RETURN_IF_ERROR(LockForCall(ctx, lock, entry->id));
  Timer timer;
  NGF_ASSIGN_OR_RETURN(const mapping::RenderedView v,
                       entry->scene->Render(K, T_W_C, static_cast<int>(ds)));
  lock.unlock();
  ToProto(v.depth_m, rep->mutable_depth());
  ColorImage rgb(v.rgb.width(), v.rgb.height(), 3);
  for (size_t i = 0; i < rgb.vector().size(); ++i) {
    rgb.vector()[i] = static_cast<uint8_t>(std::clamp(v.rgb.vector()[i], 0.f, 1.f) * 255.f + 0.5f);
  }
  ToProto(rgb, rep->mutable_color());
  ToProto(v.graspness, rep->mutable_graspness());
  ToProto(Kd, rep->mutable_intrinsics());
  rep->set_total_ms(timer.ElapsedMs());
  return absl::OkStatus();
}

absl::Status NgfService::DoExportMesh(grpc::CallbackServerContext* ctx,
                                      const v1::ExportMeshRequest& req, v1::ExportMeshReply* rep) {
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Get(req.scene_id()));
  scene::MeshColoring coloring = scene::MeshColoring::kGraspness;
  if (req.coloring() == v1::MESH_COLORING_APPEARANCE) {
    coloring = scene::MeshColoring::kAppearance;
  } else if (req.coloring() != v1::MESH_COLORING_GRASPNESS &&
             req.coloring() != v1::MESH_COLORING_UNSPECIFIED) {
    return absl::InvalidArgumentError(
        absl::StrCat("export_mesh.coloring: unknown ", static_cast<int>(req.coloring())));
  }
  std::shared_lock<std::shared_timed_mutex> lock(entry->mu, std::defer_lock);
  NGF_RETURN_IF_ERROR(LockForCall(ctx, lock, entry->id));
  const TriangleMesh mesh = entry->scene->ExportMesh(coloring);
  rep->set_scene_version(static_cast<uint64_t>(entry->scene->num_views()));
  lock.unlock();
  if (mesh.vertices.empty()) {
    return absl::FailedPreconditionError(absl::StrCat("export_mesh: scene '", entry->id,
                                                      "' has no mesh yet (observe a frame first)"));
  }
  NGF_ASSIGN_OR_RETURN(std::string ply, io::EncodePly(mesh));
  rep->set_ply(std::move(ply));
  rep->set_vertices(static_cast<uint32_t>(mesh.vertices.size()));
  rep->set_triangles(static_cast<uint32_t>(mesh.faces.size()));
  return absl::OkStatus();
}

}  // namespace ngf::server
