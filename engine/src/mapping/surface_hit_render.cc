// Mapper::RenderSurfaceHits: the planner's sample-light render, the mesh hit refined on the field.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <cmath>

#include "mapping/planner_ray.h"
#include "mapping/surface_crossing.h"
#include "ngf/core/status.h"
#include "ngf/mapping/mapper.h"
#include "ngf/render/rays.h"

namespace ngf::mapping {
namespace {

constexpr int kTileRays = 64;
constexpr int kMaxSamples = SurfaceHitOptions::kMaxSamples;

}  // namespace

absl::Status SurfaceHitOptions::Validate() const {
  if (samples < 2 || samples > kMaxSamples) {
    return InvalidArgument("SurfaceHitOptions.samples = ", samples, " is outside [2, ", kMaxSamples,
                           "]");
  }
  if (!(half_width_m >= 0.0005f && half_width_m <= 0.05f)) {
    return InvalidArgument("SurfaceHitOptions.half_width_m = ", half_width_m,
                           " is outside [0.0005, 0.05]");
  }
  return absl::OkStatus();
}

absl::StatusOr<RenderedView> Mapper::RenderSurfaceHits(const CameraIntrinsics& K, const SE3& T_W_C,
                                                       const SurfaceHitOptions& options) const {
  NGF_RETURN_IF_ERROR(internal::ValidatePlannerCamera(K, T_W_C));
  NGF_RETURN_IF_ERROR(options.Validate());
  if (surface_guide_ == nullptr) {
    return FailedPrecondition("the surface-hit render needs the surface guide mesh");
  }
  RenderedView out = internal::PlannerView(K);
  const internal::PlannerHeads heads(*this);
  geometry::RayHits hits;
  surface_guide_->CastCamera(K, T_W_C, &hits);
  const int n = options.samples;
  const float h = options.half_width_m;
  const int num_pixels = K.width * K.height;
  tbb::parallel_for(
      tbb::blocked_range<int>(0, num_pixels, kTileRays),
      [&](const auto& range) {
        float t[kTileRays * kMaxSamples], sdf[kTileRays * kMaxSamples];
        Vec3f pts[kTileRays * kMaxSamples], surface[kTileRays];
        render::Ray ray[kTileRays];
        int pixel[kTileRays];
        int rays = 0;
        for (int p = range.begin(); p != range.end(); ++p) {
          if (!hits.hit(p)) continue;
          ray[rays] = render::PixelRay(K, T_W_C, p % K.width, p / K.width);
          const float D = hits.t[p];
          for (int i = 0; i < n; ++i) {
            const float ti = std::max(0.0f, D - h + 2.0f * h * i / (n - 1));
            t[rays * n + i] = ti;
            pts[rays * n + i] = ray[rays].origin + ti * ray[rays].direction;
          }
          pixel[rays++] = p;
        }
        if (rays == 0) return;
        heads.geometry().Evaluate(absl::MakeConstSpan(pts, rays * n),
                                  absl::MakeSpan(sdf, rays * n));
        float depth[kTileRays];
        for (int k = 0; k < rays; ++k) {
          // The field's + → − crossing nearest the mesh hit; the hit itself when the field has
          // none within ± h there.
          const float D = hits.t[pixel[k]];
          const float z = internal::NearestSurfaceCrossing(t + k * n, sdf + k * n, n, D);
          depth[k] = z > 0 ? z : D;
          surface[k] = ray[k].origin + depth[k] * ray[k].direction;
        }
        float grasp[kTileRays];
        heads.graspness().Evaluate(absl::MakeConstSpan(surface, rays), absl::MakeSpan(grasp, rays));
        for (int k = 0; k < rays; ++k) {
          const int p = pixel[k];
          out.depth_m.vector()[p] = depth[k];
          out.surface_depth_m.vector()[p] = depth[k];
          out.graspness.vector()[p] = grasp[k];
          out.weight_sum.vector()[p] = 1.0f;
        }
      },
      tbb::simple_partitioner());
  return out;
}

}  // namespace ngf::mapping
