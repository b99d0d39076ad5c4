// Mapper::RenderNearSurface: the planner's few-sample render around the mesh.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

#include "mapping/surface_crossing.h"
#include "ngf/core/status.h"
#include "ngf/mapping/mapper.h"
#include "ngf/render/rays.h"
#include "ngf/render/samplers.h"
#include "ngf/render/volume.h"

namespace ngf::mapping {
namespace {

constexpr int kMaxBandSamples = 64;

}  // namespace

absl::StatusOr<RenderedView> Mapper::RenderNearSurface(const CameraIntrinsics& K, const SE3& T_W_C,
                                                       int band, int front_samples) const {
  NGF_RETURN_IF_ERROR(K.Validate());
  if (auto pose = SE3::FromMatrix(T_W_C.matrix()); !pose.ok()) {
    return Annotate(pose.status(), "render T_W_C");
  }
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
  const float tau = config_.truncation_m;
  const float spacing = config_.spacing_unit();
  const float thr = config_.head_weight_threshold;
  const Bounds3f& box = field_->bounds_W();
  field::FoldedBranch local;
  const field::FoldedBranch* geometry = folded_geometry();
  if (geometry == nullptr) {
    local.Update(*field_, field::kGeometryBranch);
    geometry = &local;
  }
  geometry::RayHits hits;
  surface_guide_->CastCamera(K, T_W_C, &hits);
  const int num_pixels = K.width * K.height;
  tbb::parallel_for(tbb::blocked_range<int>(0, num_pixels, 64), [&](const auto& range) {
    field::FieldWorkspace& ws = field::ThreadLocalWorkspace();
    float t[kMaxBandSamples], sdf[kMaxBandSamples], w[kMaxBandSamples], grasp[kMaxBandSamples];
    Vec3f pts[kMaxBandSamples], sel_pts[kMaxBandSamples];
    int sel[kMaxBandSamples];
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
      const int nfront = front_samples;
      const float front_end = std::max(t0, D - 1.5f * tau);
      render::EvenSamples(t0, front_end, absl::MakeSpan(t, nfront));
      render::NearSurfaceSamples(D, tau, absl::MakeSpan(t + nfront, band));
      const int samples = nfront + band;
      for (int i = 0; i < samples; ++i) pts[i] = ray.origin + t[i] * ray.direction;
      geometry->Evaluate(absl::MakeConstSpan(pts, samples), absl::MakeSpan(sdf, samples));
      render::RenderRay(absl::MakeConstSpan(t, samples), absl::MakeConstSpan(sdf, samples), {}, {},
                        field_->beta(), spacing, absl::MakeSpan(w, samples));
      int m = 0;
      for (int i = 0; i < samples; ++i) {
        grasp[i] = 0.0f;
        if (thr <= 0 || w[i] >= thr) {
          sel[m] = i;
          sel_pts[m++] = pts[i];
        }
      }
      if (m > 0) {
        float sel_grasp[kMaxBandSamples];
        field_->Forward(absl::MakeConstSpan(sel_pts, m), field::kGraspness, ws,
                        {{}, {}, absl::MakeSpan(sel_grasp, m)});
        for (int j = 0; j < m; ++j) grasp[sel[j]] = sel_grasp[j];
      }
      const render::RayRender rr =
          render::CompositeRay(absl::MakeConstSpan(t, samples), absl::MakeConstSpan(w, samples), {},
                               absl::MakeConstSpan(grasp, samples));
      out.depth_m.at(u, v) = rr.depth;
      out.graspness.at(u, v) = rr.graspness;
      out.weight_sum.at(u, v) = rr.weight_sum;
      out.surface_depth_m.at(u, v) = internal::NearestSurfaceCrossing(t, sdf, samples, rr.depth);
    }
  });
  return out;
}

}  // namespace ngf::mapping
