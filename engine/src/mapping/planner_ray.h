// One ray of the planner's renders (near-surface and dense), decoded and composited at given
// samples (internal to mapping).
#ifndef NGF_SRC_MAPPING_PLANNER_RAY_H_
#define NGF_SRC_MAPPING_PLANNER_RAY_H_

#include <algorithm>
#include <cmath>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "ngf/core/status.h"
#include "ngf/field/field.h"
#include "ngf/field/folded_branch.h"
#include "ngf/mapping/mapper.h"
#include "ngf/render/rays.h"
#include "ngf/render/samplers.h"
#include "ngf/render/volume.h"

namespace ngf::mapping::internal {

// The geometry and graspness heads of a planner render: the mapper's folded branches when they
// are current, else folds made here (for a scene just loaded).
class PlannerHeads {
 public:
  explicit PlannerHeads(const Mapper& mapper)
      : geometry_(mapper.folded_geometry()), graspness_(mapper.folded_graspness()) {
    if (geometry_ == nullptr) {
      local_geometry_.Update(mapper.field(), field::kGeometryBranch);
      geometry_ = &local_geometry_;
    }
    if (graspness_ == nullptr) {
      local_graspness_.Update(mapper.field(), field::kGraspnessBranch);
      graspness_ = &local_graspness_;
    }
  }
  const field::FoldedBranch& geometry() const { return *geometry_; }
  const field::FoldedBranch& graspness() const { return *graspness_; }

 private:
  const field::FoldedBranch* geometry_;
  const field::FoldedBranch* graspness_;
  field::FoldedBranch local_geometry_, local_graspness_;
};

// The camera of a planner render checked: valid intrinsics and a rigid T_W_C.
inline absl::Status ValidatePlannerCamera(const CameraIntrinsics& K, const SE3& T_W_C) {
  NGF_RETURN_IF_ERROR(K.Validate());
  if (auto pose = SE3::FromMatrix(T_W_C.matrix()); !pose.ok()) {
    return Annotate(pose.status(), "render T_W_C");
  }
  return absl::OkStatus();
}

// The images every planner render fills (depth_m, graspness, weight_sum, surface_depth_m), K's
// size, zero.
inline RenderedView PlannerView(const CameraIntrinsics& K) {
  RenderedView out;
  out.depth_m = DepthImage(K.width, K.height, 1, 0.0f);
  out.graspness = FloatImage(K.width, K.height, 1, 0.0f);
  out.weight_sum = FloatImage(K.width, K.height, 1, 0.0f);
  out.surface_depth_m = DepthImage(K.width, K.height, 1, 0.0f);
  return out;
}

// Scratch and results of one ray, on the stack of the caller.
struct PlannerRay {
  static constexpr int kMaxSamples = 256;
  float t[kMaxSamples], sdf[kMaxSamples], w[kMaxSamples], grasp[kMaxSamples];
  Vec3f pts[kMaxSamples];
  int n = 0;
};

// The released code's mesh-free samples of a ray inside the box [t0, t1]: `uniform` even
// samples give the TSDF, the one with the smallest |s| is the pseudo-surface S, then
// `resampled` even samples on [t0, min(1.2·S, t1)] and `band` on S ± 1.5τ (none behind the
// camera), sorted, into r.t
// (r.n set). r.pts and r.sdf are scratch here.
inline void DenseRaySamples(const field::FoldedBranch& geometry, const render::Ray& ray, float t0,
                            float t1, int uniform, int resampled, int band, float truncation_m,
                            PlannerRay& r) {
  render::EvenSamples(t0, t1, absl::MakeSpan(r.t, uniform));
  for (int i = 0; i < uniform; ++i) r.pts[i] = ray.origin + r.t[i] * ray.direction;
  geometry.Evaluate(absl::MakeConstSpan(r.pts, uniform), absl::MakeSpan(r.sdf, uniform));
  int nearest = 0;
  for (int i = 1; i < uniform; ++i) {
    if (std::abs(r.sdf[i]) < std::abs(r.sdf[nearest])) nearest = i;
  }
  const float S = r.t[nearest];
  render::EvenSamples(t0, std::max(t0, std::min(1.2f * S, t1)), absl::MakeSpan(r.t, resampled));
  render::NearSurfaceSamples(S, truncation_m, absl::MakeSpan(r.t + resampled, band));
  r.n = resampled + band;
  // A pseudo-surface closer to the camera than the band's half-width (a camera inside the box,
  // near a surface) would put band samples behind the camera.
  for (int i = resampled; i < r.n; ++i) r.t[i] = std::max(r.t[i], 0.0f);
  std::sort(r.t, r.t + r.n);
}

// The TSDF through `geometry` at the n samples t of `ray`, the rendering weights, the graspness
// through `graspness` (both folded branches of `field`) at the samples whose weight is
// ≥ head_threshold (all when ≤ 0; 0 elsewhere), and their composite.
inline render::RayRender ShadePlannerRay(const field::NeuralGraspnessField& field,
                                         const field::FoldedBranch& geometry,
                                         const field::FoldedBranch& graspness, float spacing_unit,
                                         float head_threshold, const render::Ray& ray,
                                         PlannerRay& r) {
  const int n = r.n;
  for (int i = 0; i < n; ++i) r.pts[i] = ray.origin + r.t[i] * ray.direction;
  geometry.Evaluate(absl::MakeConstSpan(r.pts, n), absl::MakeSpan(r.sdf, n));
  render::RenderRay(absl::MakeConstSpan(r.t, n), absl::MakeConstSpan(r.sdf, n), {}, {},
                    field.beta(), spacing_unit, absl::MakeSpan(r.w, n));
  int sel[PlannerRay::kMaxSamples];
  Vec3f sel_pts[PlannerRay::kMaxSamples];
  int m = 0;
  for (int i = 0; i < n; ++i) {
    r.grasp[i] = 0.0f;
    if (head_threshold <= 0 || r.w[i] >= head_threshold) {
      sel[m] = i;
      sel_pts[m++] = r.pts[i];
    }
  }
  if (m > 0) {
    float sel_grasp[PlannerRay::kMaxSamples];
    graspness.Evaluate(absl::MakeConstSpan(sel_pts, m), absl::MakeSpan(sel_grasp, m));
    for (int j = 0; j < m; ++j) r.grasp[sel[j]] = sel_grasp[j];
  }
  return render::CompositeRay(absl::MakeConstSpan(r.t, n), absl::MakeConstSpan(r.w, n), {},
                              absl::MakeConstSpan(r.grasp, n));
}

}  // namespace ngf::mapping::internal

#endif  // NGF_SRC_MAPPING_PLANNER_RAY_H_
