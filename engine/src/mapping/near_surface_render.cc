// Mapper::RenderNearSurface: the planner's few-sample render around the mesh.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <cmath>
#include <limits>
#include <memory>

#include "mapping/planner_ray.h"
#include "mapping/surface_crossing.h"
#include "ngf/core/status.h"
#include "ngf/mapping/mapper.h"
#include "ngf/render/ray_uncertainty.h"
#include "ngf/render/rays.h"
#include "ngf/render/samplers.h"
#include "ngf/render/volume.h"

namespace ngf::mapping {
namespace {

constexpr int kMaxBandSamples = 64;
// Rays per tile (TBB's simple partitioner keeps every chunk at most this long).
constexpr int kTileRays = 32;

// Per-thread scratch of one tile: no allocation per tile or ray.
struct TileBuffers {
  static constexpr int kSamples = kTileRays * kMaxBandSamples;
  float t[kSamples], sdf[kSamples], w[kSamples], grasp[kSamples], sel_grasp[kSamples];
  Vec3f pts[kSamples], sel_pts[kSamples];
  int sel[kSamples];
};

TileBuffers& ThreadTileBuffers() {
  thread_local std::unique_ptr<TileBuffers> buffers = std::make_unique<TileBuffers>();
  return *buffers;
}

}  // namespace

absl::StatusOr<RenderedView> Mapper::RenderNearSurface(const CameraIntrinsics& K, const SE3& T_W_C,
                                                       const NearSurfaceOptions& options) const {
  NGF_RETURN_IF_ERROR(internal::ValidatePlannerCamera(K, T_W_C));
  const int band = options.band, front_samples = options.front_samples;
  if (band < 2 || front_samples < 0 || band + front_samples > kMaxBandSamples) {
    return InvalidArgument("near-surface render: ", band, " band and ", front_samples,
                           " front samples (band ≥ 2, front ≥ 0, at most ", kMaxBandSamples,
                           " in all)");
  }
  if (surface_guide_ == nullptr) {
    return FailedPrecondition("the near-surface render needs the surface guide mesh");
  }
  RenderedView out = internal::PlannerView(K);
  if (options.weight_entropy) out.weight_entropy = FloatImage(K.width, K.height, 1, 0.0f);
  if (options.prior_variance) out.variance_reduction = FloatImage(K.width, K.height, 1, 0.0f);
  const float tau = config_.truncation_m;
  const float spacing = config_.spacing_unit();
  const float thr = config_.head_weight_threshold;
  const Bounds3f& box = field_->bounds_W();
  const internal::PlannerHeads heads(*this);
  const field::FoldedBranch* geometry = &heads.geometry();
  const field::FoldedBranch* graspness = &heads.graspness();
  geometry::RayHits hits;
  surface_guide_->CastCamera(K, T_W_C, &hits);
  const int num_pixels = K.width * K.height;
  const int n = front_samples + band;
  // Tiles of up to kTileRays pixels: their samples go through each head in one call.
  tbb::parallel_for(
      tbb::blocked_range<int>(0, num_pixels, kTileRays),
      [&](const auto& range) {
        TileBuffers& tb = ThreadTileBuffers();
        int pixel[kTileRays];
        int rays = 0;
        for (int p = range.begin(); p != range.end(); ++p) {
          if (!hits.hit(p)) continue;
          const int u = p % K.width, v = p / K.width;
          const render::Ray ray = render::PixelRay(K, T_W_C, u, v);
          float t0, t1;
          if (!render::IntersectBox(ray.origin, ray.direction, box, &t0, &t1)) continue;
          const float D = hits.t[p];
          if (!(D >= t0 && D <= t1)) continue;
          // Free space in front of the band (what a dense render sees of floaters there), then
          // the band.
          float* t = tb.t + rays * n;
          render::EvenSamples(t0, std::max(t0, D - 1.5f * tau), absl::MakeSpan(t, front_samples));
          render::NearSurfaceSamples(D, tau, absl::MakeSpan(t + front_samples, band));
          // A hit closer than 1.5τ to the camera (inside the box): no band sample behind it.
          for (int i = front_samples; i < n; ++i) t[i] = std::max(t[i], 0.0f);
          for (int i = 0; i < n; ++i) tb.pts[rays * n + i] = ray.origin + t[i] * ray.direction;
          pixel[rays++] = p;
        }
        if (rays == 0) return;
        const int total = rays * n;
        geometry->Evaluate(absl::MakeConstSpan(tb.pts, total), absl::MakeSpan(tb.sdf, total));
        int m = 0;
        for (int k = 0; k < rays; ++k) {
          const int off = k * n;
          render::RenderRay(absl::MakeConstSpan(tb.t + off, n),
                            absl::MakeConstSpan(tb.sdf + off, n), {}, {}, field_->beta(), spacing,
                            absl::MakeSpan(tb.w + off, n));
          for (int i = off; i < off + n; ++i) {
            tb.grasp[i] = 0.0f;
            if (thr <= 0 || tb.w[i] >= thr) {
              tb.sel[m] = i;
              tb.sel_pts[m++] = tb.pts[i];
            }
          }
        }
        graspness->Evaluate(absl::MakeConstSpan(tb.sel_pts, m), absl::MakeSpan(tb.sel_grasp, m));
        for (int j = 0; j < m; ++j) tb.grasp[tb.sel[j]] = tb.sel_grasp[j];
        for (int k = 0; k < rays; ++k) {
          const int off = k * n, u = pixel[k] % K.width, v = pixel[k] / K.width;
          const float* t = tb.t + off;
          const float* w = tb.w + off;
          const render::RayRender rr =
              render::CompositeRay(absl::MakeConstSpan(t, n), absl::MakeConstSpan(w, n), {},
                                   absl::MakeConstSpan(tb.grasp + off, n));
          out.depth_m.at(u, v) = rr.depth;
          out.graspness.at(u, v) = rr.graspness;
          out.weight_sum.at(u, v) = rr.weight_sum;
          out.surface_depth_m.at(u, v) =
              internal::NearestSurfaceCrossing(t, tb.sdf + off, n, rr.depth);
          if (options.weight_entropy) {
            out.weight_entropy.at(u, v) =
                static_cast<float>(render::WeightEntropy(absl::MakeConstSpan(w, n)));
          }
          if (options.prior_variance) {
            float ws[kMaxBandSamples], variance[kMaxBandSamples];
            Vec3f pts[kMaxBandSamples];
            int q = 0;
            for (int i = 0; i < n; ++i) {
              if (thr <= 0 || w[i] >= thr) {
                ws[q] = w[i];
                pts[q++] = tb.pts[off + i];
              }
            }
            options.prior_variance(absl::MakeConstSpan(pts, q), absl::MakeSpan(variance, q));
            out.variance_reduction.at(u, v) = static_cast<float>(render::VarianceReduction(
                absl::MakeConstSpan(ws, q), absl::MakeConstSpan(variance, q)));
          }
        }
      },
      tbb::simple_partitioner());
  return out;
}

}  // namespace ngf::mapping
