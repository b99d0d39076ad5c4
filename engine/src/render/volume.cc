#include "ngf/render/volume.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace ngf::render {
namespace {

constexpr float kEps = 1e-10f;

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

// For samples [lo, lo + m) of a ray: δ_i (Spacing), sig_i = sigmoid(−β·s_i)
// and α_i = 1 − exp(−β·sig_i·δ_i), the exponentials vectorised (Eigen's exp,
// within a few ulp of std::exp), into delta/sig/alpha[0, m).
void AlphaTerms(absl::Span<const float> t, absl::Span<const float> sdf, size_t lo, size_t m,
                float beta, float spacing_unit, float* delta, float* sig, float* alpha) {
  for (size_t j = 0; j < m; ++j) delta[j] = Spacing(t, lo + j, spacing_unit);
  using A = Eigen::Map<Eigen::ArrayXf>;
  const Eigen::Index k = static_cast<Eigen::Index>(m);
  A d(delta, k), sg(sig, k), al(alpha, k);
  const Eigen::Map<const Eigen::ArrayXf> s(sdf.data() + lo, k);
  // sigmoid(−βs) = 1 / (1 + exp(βs)); exp overflow to +inf gives 0, as it should.
  sg = ((beta * s).exp() + 1.0f).inverse();
  al = 1.0f - (-beta * sg * d).exp();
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
  constexpr size_t kBlock = 64;
  alignas(64) float delta[kBlock], sig[kBlock], alpha[kBlock];
  float T = 1.0f;
  for (size_t lo = 0; lo < t.size(); lo += kBlock) {
    const size_t m = std::min(kBlock, t.size() - lo);
    AlphaTerms(t, sdf, lo, m, beta, spacing_unit, delta, sig, alpha);
    for (size_t j = 0; j < m; ++j) {
      weights[lo + j] = alpha[j] * T;
      T *= 1.0f - alpha[j] + kEps;
    }
  }
  return CompositeRay(t, weights.first(t.size()), rgb, grasp);
}

float RenderRayBackward(absl::Span<const float> t, absl::Span<const float> sdf,
                        absl::Span<const float> rgb, absl::Span<const float> grasp, float beta,
                        float spacing_unit, absl::Span<const float> weights, const RayRenderGrad& g,
                        absl::Span<float> d_sdf, absl::Span<float> d_rgb,
                        absl::Span<float> d_grasp) {
  const int n = static_cast<int>(t.size());
  // Recompute α and T forward: stack buffers up to kMaxRaySamples, the heap beyond.
  alignas(64) float stack[4 * kMaxRaySamples];
  std::vector<float> heap;
  float* buf = stack;
  if (n > kMaxRaySamples) {
    heap.resize(4 * static_cast<size_t>(n));
    buf = heap.data();
  }
  const size_t cap = n > kMaxRaySamples ? static_cast<size_t>(n) : kMaxRaySamples;
  float* alpha_buf = buf;
  float* T_buf = buf + cap;
  float* delta_buf = buf + 2 * cap;
  float* sig_buf = buf + 3 * cap;
  AlphaTerms(t, sdf, 0, n, beta, spacing_unit, delta_buf, sig_buf, alpha_buf);
  float T_run = 1.0f;
  for (int i = 0; i < n; ++i) {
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
    const float sig = sig_buf[k];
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
