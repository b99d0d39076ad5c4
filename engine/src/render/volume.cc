#include "ngf/render/volume.h"

#include <algorithm>
#include <cmath>

namespace ngf::render {
namespace {

constexpr float kEps = 1e-10f;

inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// δ_i of sample i: 1 for ESLAM's unit spacing, else the length of the cell
// between the midpoints to its neighbours (a midpoint rule: sample i stands for
// the absorption around t_i; the end samples take the full gap to their one
// neighbour), in units of `spacing_unit`.
inline float Spacing(absl::Span<const float> t, size_t i, float spacing_unit) {
  if (spacing_unit <= 0 || t.size() < 2) return 1.0f;
  const size_t n = t.size();
  const float d = i == 0       ? t[1] - t[0]
                  : i + 1 == n ? t[i] - t[i - 1]
                               : 0.5f * (t[i + 1] - t[i - 1]);
  return std::max(d, 0.0f) / spacing_unit;
}

}  // namespace

RayRender CompositeRay(absl::Span<const float> t, absl::Span<const float> weights,
                       absl::Span<const float> rgb, absl::Span<const float> grasp) {
  RayRender r;
  for (size_t i = 0; i < t.size(); ++i) {
    const float w = weights[i];
    r.depth += w * t[i];
    r.weight_sum += w;
    if (!rgb.empty()) {
      for (int c = 0; c < 3; ++c) r.rgb[c] += w * rgb[3 * i + c];
    }
    if (!grasp.empty()) r.graspness += w * grasp[i];
  }
  return r;
}

RayRender RenderRay(absl::Span<const float> t, absl::Span<const float> sdf,
                    absl::Span<const float> rgb, absl::Span<const float> grasp, float beta,
                    float spacing_unit, absl::Span<float> weights) {
  float T = 1.0f;
  for (size_t i = 0; i < t.size(); ++i) {
    const float sigma = beta * Sigmoid(-beta * sdf[i]);
    const float alpha = 1.0f - std::exp(-sigma * Spacing(t, i, spacing_unit));
    weights[i] = alpha * T;
    T *= 1.0f - alpha + kEps;
  }
  return CompositeRay(t, weights.first(t.size()), rgb, grasp);
}

float RenderRayBackward(absl::Span<const float> t, absl::Span<const float> sdf,
                        absl::Span<const float> rgb, absl::Span<const float> grasp, float beta,
                        float spacing_unit, absl::Span<const float> weights, const RayRenderGrad& g,
                        absl::Span<float> d_sdf, absl::Span<float> d_rgb,
                        absl::Span<float> d_grasp) {
  const int n = static_cast<int>(t.size());
  // Recompute α and T forward (n ≤ kMaxRaySamples).
  float alpha_buf[kMaxRaySamples], T_buf[kMaxRaySamples], delta_buf[kMaxRaySamples];
  float T_run = 1.0f;
  for (int i = 0; i < n; ++i) {
    delta_buf[i] = Spacing(t, i, spacing_unit);
    alpha_buf[i] = 1.0f - std::exp(-beta * Sigmoid(-beta * sdf[i]) * delta_buf[i]);
    T_buf[i] = T_run;
    T_run *= 1.0f - alpha_buf[i] + kEps;
  }
  // e_i = dL/dw_i.
  float d_beta = 0;
  float suffix = 0;  // Σ_{i>k} e_i w_i
  for (int k = n - 1; k >= 0; --k) {
    float e = g.depth * t[k];
    if (!rgb.empty()) {
      for (int c = 0; c < 3; ++c) {
        e += g.rgb[c] * rgb[3 * k + c];
        d_rgb[3 * k + c] = g.rgb[c] * weights[k];
      }
    }
    if (!grasp.empty()) {
      e += g.graspness * grasp[k];
      d_grasp[k] = g.graspness * weights[k];
    }
    const float sig = Sigmoid(-beta * sdf[k]);
    const float alpha = alpha_buf[k];
    const float q = 1.0f - alpha + kEps;
    const float T = T_buf[k];
    const float d_alpha = e * T - suffix / q;
    suffix += e * weights[k];
    const float d_sigma = d_alpha * (1.0f - alpha) * delta_buf[k];
    const float dsig = sig * (1.0f - sig);
    d_sdf[k] = d_sigma * (-beta * beta * dsig);
    d_beta += d_sigma * (sig - beta * dsig * sdf[k]);
  }
  return d_beta;
}

}  // namespace ngf::render
