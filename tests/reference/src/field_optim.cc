#include "ngf/reference/field_optim.h"

#include <cmath>

namespace ngf::reference {

using field::FieldGradients;
using field::kChannels;
using field::kNumBranches;

void ReduceReference(absl::Span<FieldGradients* const> parts, FieldGradients* out) {
  for (FieldGradients* part : parts) {
    for (int b = 0; b < kNumBranches; ++b) {
      for (uint32_t t : part->touched_texels(b)) {
        float* dst = out->TouchTexel(b, t);
        const float* src = part->touched_plane_grad(b) + size_t{t} * kChannels;
        for (int c = 0; c < kChannels; ++c) dst[c] += src[c];
      }
      for (size_t i = 0; i < out->decoder_grad(b).size(); ++i) {
        out->decoder_grad(b)[i] += part->decoder_grad(b)[i];
      }
    }
    out->beta_grad() += part->beta_grad();
    part->Clear();
  }
}

namespace {

struct Consts {
  float beta1, beta2, eps, step_size, sqrt_bc2;
};

Consts MakeConsts(const field::AdamOptions& o, int group, int64_t t) {
  const double bc1 = 1.0 - std::pow(static_cast<double>(o.beta1), static_cast<double>(t));
  const double bc2 = 1.0 - std::pow(static_cast<double>(o.beta2), static_cast<double>(t));
  return {o.beta1, o.beta2, o.eps, static_cast<float>(o.lr[group] / bc1),
          static_cast<float>(std::sqrt(bc2))};
}

// The per-element formula of sparse_adam.h, in float.
void Update(float& p, float& m, float& v, float g, const Consts& k) {
  m = k.beta1 * m + (1.0f - k.beta1) * g;
  v = k.beta2 * v + (1.0f - k.beta2) * (g * g);
  const float denom = std::sqrt(v) / k.sqrt_bc2 + k.eps;
  p -= k.step_size * (m / denom);
}

void UpdateAll(absl::Span<float> p, absl::Span<float> m, absl::Span<float> v,
               absl::Span<const float> g, const Consts& k) {
  for (size_t i = 0; i < p.size(); ++i) Update(p[i], m[i], v[i], g.empty() ? 0.0f : g[i], k);
}

}  // namespace

void DenseAdamReference::Step(const FieldGradients& grads, field::NeuralGraspnessField* f) {
  Consts k[field::kNumParamGroups] = {};
  bool active[field::kNumParamGroups] = {};
  for (int g = 0; g < field::kNumParamGroups; ++g) {
    active[g] = options_.lr[g] > 0;
    if (active[g]) k[g] = MakeConsts(options_, g, ++state_.step(g));
  }
  for (int b = 0; b < kNumBranches; ++b) {
    const int pg = field::PlaneGroup(b), dg = field::DecoderGroup(b);
    if (active[pg]) {
      UpdateAll(f->planes(b).data(), state_.plane_m(b), state_.plane_v(b), grads.plane_grad(b),
                k[pg]);
    }
    if (active[dg]) {
      UpdateAll(f->decoder(b).params(), state_.decoder_m(b), state_.decoder_v(b),
                grads.decoder_grad(b), k[dg]);
    }
  }
  if (active[field::kDecodersGroup]) {
    Update(f->beta(), state_.beta_m(), state_.beta_v(), grads.beta_grad(),
           k[field::kDecodersGroup]);
  }
}

}  // namespace ngf::reference
