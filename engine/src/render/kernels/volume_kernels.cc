// Volume rendering of one ray for one ISA (compiled once per kernel ISA, see
// volume_kernels.h): the per-sample density and opacity terms vectorised (exp), the
// transmittance recursion and the composite in sample order.
#include "render/kernels/volume_kernels.h"

#include "core/kernel_simd.h"

namespace ngf::render::internal::NGF_ISA_NS {
namespace {

using namespace ::ngf::simd::NGF_ISA_NS;  // NOLINT(build/namespaces)

constexpr float kEps = 1e-10f;

// δ_i of sample i: 1 for ESLAM's unit spacing, else the length of the cell between the
// midpoints to its neighbours (the end samples take the full gap to their one neighbour), in
// units of `spacing_unit`; a negative gap counts as 0.
NGF_KERNEL_INLINE float Spacing(const float* t, size_t n, size_t i, float spacing_unit) {
  if (spacing_unit <= 0 || n < 2) return 1.0f;
  const float d = i == 0       ? t[1] - t[0]
                  : i + 1 == n ? t[i] - t[i - 1]
                               : 0.5f * (t[i + 1] - t[i - 1]);
  return (d > 0.0f ? d : 0.0f) / spacing_unit;
}

// For samples [lo, lo + m): δ_i, sig_i = sigmoid(−β·s_i) and α_i = 1 − exp(−β·sig_i·δ_i) into
// delta/sig/alpha[0, m); whole vectors, then the tail through zero-padded vectors.
void AlphaTerms(const float* t, const float* sdf, size_t n, size_t lo, size_t m, float beta,
                float spacing_unit, float* delta, float* sig, float* alpha) {
  for (size_t j = 0; j < m; ++j) delta[j] = Spacing(t, n, lo + j, spacing_unit);
  const VF b = Splat(beta), one = Splat(1.0f);
  auto terms = [&](VF s, VF d, VF* sg, VF* al) {
    // sigmoid(−βs) = 1 / (1 + exp(βs)); exp overflow to +inf gives 0, as it should.
    *sg = one / (Exp(b * s) + one);
    *al = one - Exp(-(b * *sg) * d);
  };
  size_t j = 0;
  for (; j + kLanes <= m; j += kLanes) {
    VF sg, al;
    terms(Load(sdf + lo + j), Load(delta + j), &sg, &al);
    Store(sig + j, sg);
    Store(alpha + j, al);
  }
  if (j < m) {
    float s[kLanes] = {}, d[kLanes] = {}, sg_out[kLanes], al_out[kLanes];
    for (size_t k = 0; j + k < m; ++k) {
      s[k] = sdf[lo + j + k];
      d[k] = delta[j + k];
    }
    VF sg, al;
    terms(Load(s), Load(d), &sg, &al);
    Store(sg_out, sg);
    Store(al_out, al);
    for (size_t k = 0; j + k < m; ++k) {
      sig[j + k] = sg_out[k];
      alpha[j + k] = al_out[k];
    }
  }
}

Composite CompositeRay(const float* t, const float* weights, const float* rgb, const float* grasp,
                       size_t n) {
  Composite r = {0, {0, 0, 0}, 0, 0};
  for (size_t i = 0; i < n; ++i) {
    const float w = weights[i];
    r.depth += w * t[i];
    r.weight_sum += w;
    if (rgb != nullptr) {
      for (int c = 0; c < 3; ++c) r.rgb[c] += w * rgb[3 * i + c];
    }
    if (grasp != nullptr) r.graspness += w * grasp[i];
  }
  return r;
}

Composite RenderRay(const float* t, const float* sdf, const float* rgb, const float* grasp,
                    size_t n, float beta, float spacing_unit, float* weights) {
  constexpr size_t kBlock = 64;
  alignas(64) float delta[kBlock], sig[kBlock], alpha[kBlock];
  float T = 1.0f;
  for (size_t lo = 0; lo < n; lo += kBlock) {
    const size_t m = n - lo < kBlock ? n - lo : kBlock;
    AlphaTerms(t, sdf, n, lo, m, beta, spacing_unit, delta, sig, alpha);
    for (size_t j = 0; j < m; ++j) {
      weights[lo + j] = alpha[j] * T;
      T *= 1.0f - alpha[j] + kEps;
    }
  }
  return CompositeRay(t, weights, rgb, grasp, n);
}

float RenderRayBackward(const float* t, const float* sdf, const float* rgb, const float* grasp,
                        size_t n, float beta, float spacing_unit, const float* weights,
                        const CompositeGrad& g, float* d_sdf, float* d_rgb, float* d_grasp,
                        float* scratch) {
  // Recompute α and T forward.
  float* alpha_buf = scratch;
  float* T_buf = scratch + n;
  float* delta_buf = scratch + 2 * n;
  float* sig_buf = scratch + 3 * n;
  AlphaTerms(t, sdf, n, 0, n, beta, spacing_unit, delta_buf, sig_buf, alpha_buf);
  float T_run = 1.0f;
  for (size_t i = 0; i < n; ++i) {
    T_buf[i] = T_run;
    T_run *= 1.0f - alpha_buf[i] + kEps;
  }
  // e_i = dL/dw_i.
  float d_beta = 0;
  float suffix = 0;  // Σ_{i>k} e_i w_i
  for (size_t k = n; k-- > 0;) {
    float e = g.depth * t[k];
    if (rgb != nullptr) {
      for (int c = 0; c < 3; ++c) {
        e += g.rgb[c] * rgb[3 * k + c];
        d_rgb[3 * k + c] = g.rgb[c] * weights[k];
      }
    }
    if (grasp != nullptr) {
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

}  // namespace

extern const VolumeKernels kVolumeKernels;
const VolumeKernels kVolumeKernels = {NGF_ISA_NAME, CompositeRay, RenderRay, RenderRayBackward};

}  // namespace ngf::render::internal::NGF_ISA_NS
