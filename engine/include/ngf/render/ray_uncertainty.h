// Per-ray uncertainty statistics of a volume-rendered ray, the scores of two next-best-view
// baselines (reference baselines_objects.md §3, §4) on the NGF's rendering weights w_i
// (render/volume.h).
//
//  - WeightEntropy (Lee et al., the "uncertainty policy"): the Shannon entropy (nats) of the
//    normalised weights p_i = w_i / (Σ w + 1e-8), −Σ p_i ln(p_i + 1e-8). A ray that stops on one
//    confident surface has a peaked distribution (low entropy); a ray through unconstrained space
//    spreads its weight (high entropy). 0 for a ray without weight.
//  - VarianceReduction (ActiveNeRF): each sample a Gaussian with prior variance β²_i; observing
//    the ray with noise β²(r) = Σ w_i² β²_i leaves posterior variance (1/β²_i + w_i²/β²(r))⁻¹;
//    the gain is Σ_i (β²_i − posterior_i) ≥ 0. 0 for a ray without weight.
//
// Thread safety: pure functions.
#ifndef NGF_RENDER_RAY_UNCERTAINTY_H_
#define NGF_RENDER_RAY_UNCERTAINTY_H_

#include "absl/types/span.h"

namespace ngf::render {

double WeightEntropy(absl::Span<const float> weights);

// `prior_variance` has the size of `weights`, every value > 0.
double VarianceReduction(absl::Span<const float> weights, absl::Span<const float> prior_variance);

}  // namespace ngf::render

#endif  // NGF_RENDER_RAY_UNCERTAINTY_H_
