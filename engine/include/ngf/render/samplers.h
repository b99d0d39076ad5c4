// Sample placement along rays (ESLAM/ActiveNGF defaults, DESIGN §4). All
// functions write ray parameters t (z-depth for camera rays) in ascending order.
//
//  - Stratified: n samples evenly spaced on [t0, t1]; with an Rng each is
//    redrawn uniformly between the midpoints to its neighbours (the first and
//    last use their own value as the outer limit), as ESLAM perturbs.
//  - Near-surface: for a ray with measured depth D, n samples evenly on
//    [D − 1.5τ, D + 1.5τ].
//  - Importance: n samples by inverse-CDF from the weights of coarse samples,
//    on the bins between their midpoints. Unlike the released code (which
//    skips normalising the pdf, activengf_eslam.md §8.5) the pdf is normalised.
//  - Surface-guided (for rays without depth): the caller casts the ray on the
//    current mesh with Embree; K samples evenly on [hit − 1.5τ, hit + 1.5τ],
//    falling back to stratified samples on a miss.
#ifndef NGF_RENDER_SAMPLERS_H_
#define NGF_RENDER_SAMPLERS_H_

#include "absl/types/span.h"
#include "ngf/core/random.h"
#include "ngf/core/types.h"
#include "ngf/geometry/ray_caster.h"

namespace ngf::render {

void EvenSamples(float t0, float t1, absl::Span<float> t);
// In-place ESLAM perturbation of ascending samples.
void PerturbSamples(absl::Span<float> t, Rng* rng);
// EvenSamples then, if rng != nullptr, PerturbSamples.
void StratifiedSamples(float t0, float t1, Rng* rng, absl::Span<float> t);
void NearSurfaceSamples(float depth_m, float truncation_m, absl::Span<float> t);
// `t_coarse` ascending (n ≥ 2), `weights` the same size (≥ 0). Draws
// out.size() samples (sorted) from the piecewise-constant pdf over the bins
// [mid_{i−1}, mid_i] of the interior samples (weights[1..n−2], as NeRF/ESLAM).
// Uniform draws when rng is null (deterministic, evenly spaced in CDF).
void ImportanceSamples(absl::Span<const float> t_coarse, absl::Span<const float> weights, Rng* rng,
                       absl::Span<float> out);
// Merges two ascending arrays into `out` (size a.size() + b.size()).
void MergeSorted(absl::Span<const float> a, absl::Span<const float> b, absl::Span<float> out);

// The samples of one ray with box interval [t0, t1] (t0 < t1) and a guide
// depth: the measured depth, or the mesh hit of a ray without depth.
//  - guide_t > 0: n_stratified evenly on [t0, max(t0 + 0.1 mm, min(1.2·guide_t,
//    t1))] merged with n_surface near-surface samples on guide_t ± 1.5τ;
//  - guide_t ≤ 0 (no depth, mesh miss): n_stratified + n_surface evenly on
//    [t0, t1].
// With an Rng the result is perturbed (PerturbSamples); without, it is exact.
// t.size() must be n_stratified + n_surface ≤ 512.
void GuidedRaySamples(float t0, float t1, float guide_t, int n_stratified, int n_surface,
                      float truncation_m, Rng* rng, absl::Span<float> t);

// Surface guide for rays without depth: casts every ray (origins[i],
// directions[i]) on `mesh` with Embree (64-ray streams over TBB) and writes
// the first hit's ray parameter to guide_t[i] when it lies in
// [t_near[i], t_far[i]], or 0 otherwise (a miss). All spans have the same size. For camera rays
// whose direction has z = 1 in the camera frame, the parameter is z-depth.
void SurfaceGuideDepths(const geometry::RayScene& mesh, absl::Span<const Vec3f> origins,
                        absl::Span<const Vec3f> directions, absl::Span<const float> t_near,
                        absl::Span<const float> t_far, absl::Span<float> guide_t);

}  // namespace ngf::render

#endif  // NGF_RENDER_SAMPLERS_H_
