// Mapper::RenderNearSurface: the planner's few-sample render around the mesh.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

#include "mapping/planner_ray.h"
#include "mapping/surface_crossing.h"
#include "ngf/core/status.h"
#include "ngf/mapping/mapper.h"
#include "ngf/render/ray_uncertainty.h"
#include "ngf/render/rays.h"
#include "ngf/render/samplers.h"

namespace ngf::mapping {
namespace {

constexpr int kMaxBandSamples = 64;

}  // namespace

absl::StatusOr<RenderedView> Mapper::RenderNearSurface(const CameraIntrinsics& K, const SE3& T_W_C,
                                                       const NearSurfaceOptions& options) const {
  NGF_RETURN_IF_ERROR(K.Validate());
  if (auto pose = SE3::FromMatrix(T_W_C.matrix()); !pose.ok()) {
    return Annotate(pose.status(), "render T_W_C");
  }
  const int band = options.band, front_samples = options.front_samples;
  if (band < 2 || front_samples < 0 || band + front_samples > kMaxBandSamples) {
    return InvalidArgument("near-surface render: ", band, " band and ", front_samples,
                           " front samples (band ≥ 2, front ≥ 0, at most ", kMaxBandSamples,
                           " in all)");
  }
  if (surface_guide_ == nullptr) {
    return FailedPrecondition("the near-surface render needs the surface guide mesh");
  }
  RenderedView out;
  out.depth_m = DepthImage(K.width, K.height, 1, 0.0f);
  out.graspness = FloatImage(K.width, K.height, 1, 0.0f);
  out.weight_sum = FloatImage(K.width, K.height, 1, 0.0f);
  out.surface_depth_m = DepthImage(K.width, K.height, 1, 0.0f);
  if (options.weight_entropy) out.weight_entropy = FloatImage(K.width, K.height, 1, 0.0f);
  if (options.prior_variance) out.variance_reduction = FloatImage(K.width, K.height, 1, 0.0f);
  const float tau = config_.truncation_m;
  const float spacing = config_.spacing_unit();
  const float thr = config_.head_weight_threshold;
  const Bounds3f& box = field_->bounds_W();
  field::FoldedBranch local_geometry, local_graspness;
  const field::FoldedBranch* geometry = folded_geometry();
  if (geometry == nullptr) {
    local_geometry.Update(*field_, field::kGeometryBranch);
    geometry = &local_geometry;
  }
  const field::FoldedBranch* graspness = folded_graspness();
  if (graspness == nullptr) {
    local_graspness.Update(*field_, field::kGraspnessBranch);
    graspness = &local_graspness;
  }
  geometry::RayHits hits;
  surface_guide_->CastCamera(K, T_W_C, &hits);
  const int num_pixels = K.width * K.height;
  tbb::parallel_for(tbb::blocked_range<int>(0, num_pixels, 64), [&](const auto& range) {
    internal::PlannerRay r;
    for (int p = range.begin(); p != range.end(); ++p) {
      if (!hits.hit(p)) continue;
      const int u = p % K.width, v = p / K.width;
      const render::Ray ray = render::PixelRay(K, T_W_C, u, v);
      float t0, t1;
      if (!render::IntersectBox(ray.origin, ray.direction, box, &t0, &t1)) continue;
      const float D = hits.t[p];
      if (!(D >= t0 && D <= t1)) continue;
      // Free space in front of the band (what a dense render sees of floaters there), then the
      // band.
      const float front_end = std::max(t0, D - 1.5f * tau);
      render::EvenSamples(t0, front_end, absl::MakeSpan(r.t, front_samples));
      render::NearSurfaceSamples(D, tau, absl::MakeSpan(r.t + front_samples, band));
      r.n = front_samples + band;
      const render::RayRender rr =
          internal::ShadePlannerRay(*field_, *geometry, *graspness, spacing, thr, ray, r);
      out.depth_m.at(u, v) = rr.depth;
      out.graspness.at(u, v) = rr.graspness;
      out.weight_sum.at(u, v) = rr.weight_sum;
      out.surface_depth_m.at(u, v) = internal::NearestSurfaceCrossing(r.t, r.sdf, r.n, rr.depth);
      if (options.weight_entropy) {
        out.weight_entropy.at(u, v) =
            static_cast<float>(render::WeightEntropy(absl::MakeConstSpan(r.w, r.n)));
      }
      if (options.prior_variance) {
        float w[internal::PlannerRay::kMaxSamples], variance[internal::PlannerRay::kMaxSamples];
        Vec3f pts[internal::PlannerRay::kMaxSamples];
        int m = 0;
        for (int i = 0; i < r.n; ++i) {
          if (thr <= 0 || r.w[i] >= thr) {
            w[m] = r.w[i];
            pts[m++] = r.pts[i];
          }
        }
        options.prior_variance(absl::MakeConstSpan(pts, m), absl::MakeSpan(variance, m));
        out.variance_reduction.at(u, v) = static_cast<float>(
            render::VarianceReduction(absl::MakeConstSpan(w, m), absl::MakeConstSpan(variance, m)));
      }
    }
  });
  return out;
}

}  // namespace ngf::mapping
