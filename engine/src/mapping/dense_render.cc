// Mapper::RenderDense: the released code's mesh-free candidate render, the planner's dense
// reference.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "mapping/planner_ray.h"
#include "mapping/surface_crossing.h"
#include "ngf/core/status.h"
#include "ngf/mapping/mapper.h"
#include "ngf/render/rays.h"
#include "ngf/render/samplers.h"

namespace ngf::mapping {

absl::StatusOr<RenderedView> Mapper::RenderDense(const CameraIntrinsics& K, const SE3& T_W_C,
                                                 int uniform, int resampled, int band) const {
  NGF_RETURN_IF_ERROR(internal::ValidatePlannerCamera(K, T_W_C));
  if (uniform < 2 || resampled < 2 || band < 2 || uniform > internal::PlannerRay::kMaxSamples ||
      resampled + band > internal::PlannerRay::kMaxSamples - 64) {
    return InvalidArgument("dense render: ", uniform, " uniform, ", resampled, " resampled and ",
                           band, " band samples (each ≥ 2, uniform ≤ 256, resampled + band ≤ 192)");
  }
  RenderedView out = internal::PlannerView(K);
  const float tau = config_.truncation_m;
  const float spacing = config_.spacing_unit();
  const float thr = 0;  // every sample through the graspness head, as the released code decodes
  const Bounds3f& box = field_->bounds_W();
  const internal::PlannerHeads heads(*this);
  const field::FoldedBranch* geometry = &heads.geometry();
  const field::FoldedBranch* graspness = &heads.graspness();
  const int num_pixels = K.width * K.height;
  tbb::parallel_for(tbb::blocked_range<int>(0, num_pixels, 64), [&](const auto& range) {
    internal::PlannerRay r;
    for (int p = range.begin(); p != range.end(); ++p) {
      const int u = p % K.width, v = p / K.width;
      const render::Ray ray = render::PixelRay(K, T_W_C, u, v);
      float t0, t1;
      if (!render::IntersectBox(ray.origin, ray.direction, box, &t0, &t1)) continue;
      internal::DenseRaySamples(*geometry, ray, t0, t1, uniform, resampled, band, tau, r);
      const render::RayRender rr =
          internal::ShadePlannerRay(*field_, *geometry, *graspness, spacing, thr, ray, r);
      out.depth_m.at(u, v) = rr.depth;
      out.graspness.at(u, v) = rr.graspness;
      out.weight_sum.at(u, v) = rr.weight_sum;
      out.surface_depth_m.at(u, v) = internal::NearestSurfaceCrossing(r.t, r.sdf, r.n, rr.depth);
    }
  });
  return out;
}

}  // namespace ngf::mapping
