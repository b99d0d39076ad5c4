// Volume rendering of one ray from decoded samples (ESLAM, DESIGN §4):
//   σ_i = β·sigmoid(−β·s_i)   (s = TSDF in units of τ, positive in free space)
//   α_i = 1 − exp(−σ_i·δ_i)   δ_i = 1 with spacing_unit 0 (ESLAM: the sample
//                             spacing is not used), else the length of sample
//                             i's cell, ½(t_{i+1} − t_{i−1}) (the full gap to
//                             the one neighbour at either end), / spacing_unit;
//                             a ray of one sample takes δ = 1
//   T_i = Π_{j<i} (1 − α_j + 1e−10),  w_i = α_i·T_i
//   depth = Σ w_i t_i,  colour = Σ w_i c_i,  graspness = Σ w_i g_i
// No weight normalisation and no background term. The backward pass takes
// dL/d(depth, colour, graspness) and returns dL/ds_i, dL/dc_i, dL/dg_i, dL/dβ
// (analytic; checked against finite differences in tests).
#ifndef NGF_RENDER_VOLUME_H_
#define NGF_RENDER_VOLUME_H_

#include "absl/types/span.h"
#include "ngf/core/cpu.h"

namespace ngf::render {

// The ISA of the rendering kernels in use (ngf::ActiveIsa() when this build has its kernels).
Isa KernelIsa();

// Most samples a ray may have.
inline constexpr int kMaxRaySamples = 256;

struct RayRender {
  float depth = 0;
  float rgb[3] = {0, 0, 0};
  float graspness = 0;
  float weight_sum = 0;
};

// The composite of given weights: depth = Σ w_i t_i etc., summed in sample
// order. `rgb` (3n) and `grasp` (n) may be empty.
RayRender CompositeRay(absl::Span<const float> t, absl::Span<const float> weights,
                       absl::Span<const float> rgb, absl::Span<const float> grasp);

// Computes weights w (size n) and the composite (CompositeRay of them, so the
// two give bit-identical results). `rgb` (3n, may be empty) and `grasp` (n,
// may be empty) are optional per-sample values. `t` must be ascending when
// spacing_unit > 0 (a negative spacing counts as 0).
RayRender RenderRay(absl::Span<const float> t, absl::Span<const float> sdf,
                    absl::Span<const float> rgb, absl::Span<const float> grasp, float beta,
                    float spacing_unit, absl::Span<float> weights);

struct RayRenderGrad {
  float depth = 0;
  float rgb[3] = {0, 0, 0};
  float graspness = 0;
};

// Gradients of a loss through RenderRay. Outputs: d_sdf (n), d_rgb (3n, if
// rgb given), d_grasp (n, if grasp given); returns dL/dβ. `weights` are the
// values RenderRay wrote. Any n; up to kMaxRaySamples it allocates nothing.
float RenderRayBackward(absl::Span<const float> t, absl::Span<const float> sdf,
                        absl::Span<const float> rgb, absl::Span<const float> grasp, float beta,
                        float spacing_unit, absl::Span<const float> weights,
                        const RayRenderGrad& grad, absl::Span<float> d_sdf, absl::Span<float> d_rgb,
                        absl::Span<float> d_grasp);

}  // namespace ngf::render

#endif  // NGF_RENDER_VOLUME_H_
