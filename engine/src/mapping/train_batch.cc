#include "ngf/mapping/train_batch.h"

#include <algorithm>

#include "ngf/core/random.h"
#include "ngf/mapping/mapper.h"
#include "ngf/render/rays.h"
#include "ngf/render/samplers.h"

namespace ngf::mapping {
namespace {

// Sets the guide of every ray without depth to its mesh hit (0 on a miss).
void GuideRaysWithoutDepth(const geometry::RayScene& mesh, std::vector<TrainRay>* rays) {
  std::vector<Vec3f> o, d;
  std::vector<float> t0, t1, hit;
  std::vector<size_t> index;
  for (size_t i = 0; i < rays->size(); ++i) {
    const TrainRay& r = (*rays)[i];
    if (r.depth > 0) continue;
    index.push_back(i);
    o.push_back(r.origin);
    d.push_back(r.direction);
    t0.push_back(r.t0);
    t1.push_back(r.t1);
  }
  if (index.empty()) return;
  hit.resize(index.size());
  render::SurfaceGuideDepths(mesh, o, d, t0, t1, absl::MakeSpan(hit));
  for (size_t j = 0; j < index.size(); ++j) (*rays)[index[j]].guide = hit[j];
}

}  // namespace

void DrawTrainBatch(const std::vector<Keyframe>& keyframes, const std::vector<int>& window,
                    const Bounds3f& box, const geometry::RayScene* guide,
                    const MapperConfig& config, bool grasp_phase, uint64_t seed,
                    TrainBatch* batch) {
  const float tau = config.truncation_m;
  const int spr = config.n_stratified + config.n_surface;
  batch->samples_per_ray = spr;
  batch->rays.clear();
  batch->t.clear();
  batch->counts = render::LossCounts();
  Rng rng(seed);
  const int per_frame = std::max(1, config.rays_per_iteration / static_cast<int>(window.size()));
  for (int k : window) {
    const Keyframe& kf = keyframes[k];
    for (int r = 0; r < per_frame; ++r) {
      const int u = static_cast<int>(rng.UniformInt(kf.intrinsics.width));
      const int v = static_cast<int>(rng.UniformInt(kf.intrinsics.height));
      const render::Ray ray = render::PixelRay(kf.intrinsics, kf.T_W_C, u, v);
      float t0, t1;
      if (!render::IntersectBox(ray.origin, ray.direction, box, &t0, &t1)) continue;
      const float D = kf.depth_m(u, v);
      if (D > 0 && t1 < D) continue;  // depth beyond the box
      TrainRay tr;
      tr.origin = ray.origin;
      tr.direction = ray.direction;
      tr.depth = D;
      tr.t0 = t0;
      tr.t1 = t1;
      tr.guide = D;
      if (!kf.rgb.empty()) {
        for (int c = 0; c < 3; ++c) tr.rgb[c] = kf.rgb.at(u, v, c) / 255.0f;
        tr.has_rgb = true;
      }
      if (kf.has_graspness()) {
        tr.grasp = D > 0 ? kf.graspness(u, v) : 0.0f;
        tr.has_grasp = true;
      }
      batch->rays.push_back(tr);
    }
  }
  // Rays without depth sample around the current mesh (Embree), if any.
  if (guide != nullptr) GuideRaysWithoutDepth(*guide, &batch->rays);
  batch->t.resize(batch->rays.size() * spr);
  for (size_t i = 0; i < batch->rays.size(); ++i) {
    TrainRay& tr = batch->rays[i];
    tr.first_sample = static_cast<uint32_t>(i * spr);
    Rng ray_rng(DeriveSeed(seed, i + 1));
    const absl::Span<float> ts = absl::MakeSpan(batch->t).subspan(tr.first_sample, spr);
    render::GuidedRaySamples(tr.t0, tr.t1, tr.guide, config.n_stratified, config.n_surface, tau,
                             &ray_rng, ts);
    // This ray's share of the SDF-loss normalisers (phase A only).
    if (!grasp_phase && tr.depth > 0) {
      render::LossCounts c;
      c.AddSamples(ts, tr.depth, tau);
      batch->counts.free_space += c.free_space;
      batch->counts.center += c.center;
      batch->counts.tail += c.tail;
    }
    batch->counts.depth_rays += tr.depth > 0;
    batch->counts.color_rays += tr.has_rgb;
    batch->counts.grasp_rays += tr.has_grasp;
  }
}

}  // namespace ngf::mapping
