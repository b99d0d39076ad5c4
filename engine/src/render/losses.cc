#include "ngf/render/losses.h"

#include <cmath>

namespace ngf::render {

SampleKind ClassifySample(float t, float D, float tau) {
  if (!(D > 0)) return SampleKind::kNone;
  if (t < D - tau) return SampleKind::kFreeSpace;
  const float a = std::abs(t - D);
  if (a < 0.4f * tau) return SampleKind::kCenter;
  if (a <= tau) return SampleKind::kTail;
  return SampleKind::kNone;
}

void LossCounts::AddSamples(absl::Span<const float> t, float D, float tau) {
  for (float ti : t) {
    switch (ClassifySample(ti, D, tau)) {
      case SampleKind::kFreeSpace:
        ++free_space;
        break;
      case SampleKind::kCenter:
        ++center;
        break;
      case SampleKind::kTail:
        ++tail;
        break;
      case SampleKind::kNone:
        break;
    }
  }
}

void AccumulateSdfLoss(absl::Span<const float> t, absl::Span<const float> sdf, float D, float tau,
                       const LossCounts& counts, const LossWeights& w, LossTerms* terms,
                       absl::Span<float> d_sdf) {
  if (!(D > 0)) return;
  for (size_t i = 0; i < t.size(); ++i) {
    switch (ClassifySample(t[i], D, tau)) {
      case SampleKind::kFreeSpace: {
        const float e = sdf[i] - 1.0f;
        const float inv = 1.0f / static_cast<float>(counts.free_space);
        terms->free_space += static_cast<double>(e) * e * inv;
        d_sdf[i] += w.free_space * 2.0f * e * inv;
        break;
      }
      case SampleKind::kCenter: {
        const float e = t[i] + sdf[i] * tau - D;
        const float inv = 1.0f / static_cast<float>(counts.center);
        terms->center += static_cast<double>(e) * e * inv;
        d_sdf[i] += w.sdf_center * 2.0f * e * tau * inv;
        break;
      }
      case SampleKind::kTail: {
        const float e = t[i] + sdf[i] * tau - D;
        const float inv = 1.0f / static_cast<float>(counts.tail);
        terms->tail += static_cast<double>(e) * e * inv;
        d_sdf[i] += w.sdf_tail * 2.0f * e * tau * inv;
        break;
      }
      case SampleKind::kNone:
        break;
    }
  }
}

}  // namespace ngf::render
