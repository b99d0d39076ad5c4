#include "ngf/render/samplers.h"

#include <algorithm>

namespace ngf::render {

void EvenSamples(float t0, float t1, absl::Span<float> t) {
  const size_t n = t.size();
  if (n == 0) return;
  if (n == 1) {
    t[0] = 0.5f * (t0 + t1);
    return;
  }
  const float step = (t1 - t0) / static_cast<float>(n - 1);
  for (size_t i = 0; i < n; ++i) t[i] = t0 + step * static_cast<float>(i);
}

void PerturbSamples(absl::Span<float> t, Rng* rng) {
  const size_t n = t.size();
  if (n < 2 || rng == nullptr) return;
  float prev_mid = t[0];
  for (size_t i = 0; i < n; ++i) {
    const float next_mid = i + 1 < n ? 0.5f * (t[i] + t[i + 1]) : t[i];
    const float lo = prev_mid, hi = next_mid;
    prev_mid = next_mid;
    t[i] = lo + (hi - lo) * rng->UniformF();
  }
}

void StratifiedSamples(float t0, float t1, Rng* rng, absl::Span<float> t) {
  EvenSamples(t0, t1, t);
  PerturbSamples(t, rng);
}

void NearSurfaceSamples(float depth_m, float truncation_m, absl::Span<float> t) {
  EvenSamples(depth_m - 1.5f * truncation_m, depth_m + 1.5f * truncation_m, t);
}

void ImportanceSamples(absl::Span<const float> tc, absl::Span<const float> w, Rng* rng,
                       absl::Span<float> out) {
  const size_t n = tc.size(), m = out.size();
  if (m == 0) return;
  if (n < 3) {
    EvenSamples(tc.front(), tc.back(), out);
    return;
  }
  // Bins between consecutive midpoints; bin i (1..n−2) has weight w[i].
  const size_t bins = n - 2;
  float cdf_buf[512];
  float mids_buf[513];
  const size_t nb = std::min<size_t>(bins, 511);
  float total = 0;
  for (size_t i = 0; i < nb; ++i) total += std::max(w[i + 1], 0.0f) + 1e-5f;
  cdf_buf[0] = 0;
  for (size_t i = 0; i < nb; ++i) {
    cdf_buf[i + 1] = cdf_buf[i] + (std::max(w[i + 1], 0.0f) + 1e-5f) / total;
  }
  for (size_t i = 0; i <= nb; ++i) mids_buf[i] = 0.5f * (tc[i] + tc[i + 1]);
  for (size_t k = 0; k < m; ++k) {
    const float u = rng ? rng->UniformF() : (static_cast<float>(k) + 0.5f) / static_cast<float>(m);
    const size_t hi = std::upper_bound(cdf_buf, cdf_buf + nb + 1, u) - cdf_buf;
    const size_t b = std::min(nb - 1, hi == 0 ? 0 : hi - 1);
    const float span = cdf_buf[b + 1] - cdf_buf[b];
    const float frac = span > 0 ? (u - cdf_buf[b]) / span : 0.5f;
    out[k] = mids_buf[b] + std::clamp(frac, 0.0f, 1.0f) * (mids_buf[b + 1] - mids_buf[b]);
  }
  std::sort(out.begin(), out.end());
}

void MergeSorted(absl::Span<const float> a, absl::Span<const float> b, absl::Span<float> out) {
  std::merge(a.begin(), a.end(), b.begin(), b.end(), out.begin());
}

void GuidedRaySamples(float t0, float t1, float guide_t, int n_stratified, int n_surface,
                      float truncation_m, Rng* rng, absl::Span<float> t) {
  if (guide_t > 0) {
    float strat[512], near[512];
    EvenSamples(t0, std::max(t0 + 1e-4f, std::min(1.2f * guide_t, t1)),
                absl::MakeSpan(strat, n_stratified));
    NearSurfaceSamples(guide_t, truncation_m, absl::MakeSpan(near, n_surface));
    MergeSorted(absl::MakeConstSpan(strat, n_stratified), absl::MakeConstSpan(near, n_surface), t);
    PerturbSamples(t, rng);
  } else {
    StratifiedSamples(t0, t1, rng, t);
  }
}

void SurfaceGuideDepths(const geometry::RayScene& mesh, absl::Span<const Vec3f> origins,
                        absl::Span<const Vec3f> directions, absl::Span<const float> t_near,
                        absl::Span<const float> t_far, absl::Span<float> guide_t) {
  const size_t n = guide_t.size();
  if (n == 0) return;
  // One cast from each origin over [0, ∞); the first hit counts when it lies
  // in the ray's own [t_near, t_far] (the mesh lies inside the field's box,
  // so a first hit before the box entry does not happen in practice).
  geometry::RayHits hits;
  mesh.CastRays(origins, directions, &hits);
  for (size_t i = 0; i < n; ++i) {
    const float th = hits.t[i];
    guide_t[i] = (hits.hit(i) && th >= t_near[i] && th <= t_far[i]) ? th : 0.0f;
  }
}

}  // namespace ngf::render
