// Mapping losses (ESLAM `sdf_losses` and mapping loss; DESIGN §4 weights).
// For a ray with measured depth D > 0 and samples t_i with decoded TSDF s_i
// (units of τ):
//   free space  (t < D − τ):            (s − 1)²
//   SDF centre  (|t − D| < 0.4τ):       (t + s·τ − D)²
//   SDF tail    (0.4τ ≤ |t − D| ≤ τ):   (t + s·τ − D)²
//   (t > D + τ is ignored)
// Each term is a mean over all samples of its kind in the batch; depth, colour
// and graspness are means of squared errors over the rays that have them.
// The batch total is Σ weight·mean. Because the means' denominators are
// known before any decoding (they depend only on t and D), LossNormalizer
// counts them first and the per-sample gradients are exact.
#ifndef NGF_RENDER_LOSSES_H_
#define NGF_RENDER_LOSSES_H_

#include <cstddef>

#include "absl/types/span.h"

namespace ngf::render {

// ESLAM's mapping weights, except sdf_center: ESLAM's 200 (the centre term is
// in metres², so 200·τ² = 0.32 in units of τ², against free space 5) lets the
// free-space term push the zero level 3–4 mm into convex objects; 20000
// (32 in units of τ²) holds it within ≈ 1 mm (docs/FIELD.md, "Defaults").
struct LossWeights {
  float free_space = 5.0f;
  float sdf_center = 20000.0f;
  float sdf_tail = 10.0f;
  float depth = 0.1f;
  float color = 5.0f;
  float graspness = 1.0f;
};

enum class SampleKind : unsigned char { kNone, kFreeSpace, kCenter, kTail };
SampleKind ClassifySample(float t, float depth_m, float truncation_m);

// Denominators of the batch means.
struct LossCounts {
  size_t free_space = 0, center = 0, tail = 0;
  size_t depth_rays = 0, color_rays = 0, grasp_rays = 0;
  void AddSamples(absl::Span<const float> t, float depth_m, float truncation_m);
};

// Loss terms of a batch, already divided by their counts (unweighted).
struct LossTerms {
  double free_space = 0, center = 0, tail = 0, depth = 0, color = 0, graspness = 0;
  double Total(const LossWeights& w) const {
    return w.free_space * free_space + w.sdf_center * center + w.sdf_tail * tail + w.depth * depth +
           w.color * color + w.graspness * graspness;
  }
  void Add(const LossTerms& o) {
    free_space += o.free_space;
    center += o.center;
    tail += o.tail;
    depth += o.depth;
    color += o.color;
    graspness += o.graspness;
  }
};

// Adds the SDF terms of one ray to `terms` and the weighted gradient
// dL/ds_i to d_sdf (accumulating). Returns nothing for D ≤ 0.
void AccumulateSdfLoss(absl::Span<const float> t, absl::Span<const float> sdf, float depth_m,
                       float truncation_m, const LossCounts& counts, const LossWeights& weights,
                       LossTerms* terms, absl::Span<float> d_sdf);

// Squared error (pred − target)² / count, weighted gradient 2·w·(pred − target)/count.
inline float SquaredErrorGrad(float pred, float target, size_t count, float weight, double* term) {
  const float e = pred - target;
  *term += static_cast<double>(e) * e / static_cast<double>(count);
  return 2.0f * weight * e / static_cast<float>(count);
}

}  // namespace ngf::render

#endif  // NGF_RENDER_LOSSES_H_
