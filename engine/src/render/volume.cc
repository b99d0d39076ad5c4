#include "ngf/render/volume.h"

#include <vector>

#include "render/kernels/volume_kernels.h"

namespace ngf::render {
namespace {

RayRender FromComposite(const internal::Composite& c) {
  RayRender r;
  r.depth = c.depth;
  for (int k = 0; k < 3; ++k) r.rgb[k] = c.rgb[k];
  r.graspness = c.graspness;
  r.weight_sum = c.weight_sum;
  return r;
}

const float* OrNull(absl::Span<const float> s) { return s.empty() ? nullptr : s.data(); }
float* OrNull(absl::Span<float> s) { return s.empty() ? nullptr : s.data(); }

}  // namespace

RayRender CompositeRay(absl::Span<const float> t, absl::Span<const float> weights,
                       absl::Span<const float> rgb, absl::Span<const float> grasp) {
  return FromComposite(internal::ActiveVolumeKernels().composite(
      t.data(), weights.data(), OrNull(rgb), OrNull(grasp), t.size()));
}

RayRender RenderRay(absl::Span<const float> t, absl::Span<const float> sdf,
                    absl::Span<const float> rgb, absl::Span<const float> grasp, float beta,
                    float spacing_unit, absl::Span<float> weights) {
  return FromComposite(internal::ActiveVolumeKernels().render(t.data(), sdf.data(), OrNull(rgb),
                                                              OrNull(grasp), t.size(), beta,
                                                              spacing_unit, weights.data()));
}

float RenderRayBackward(absl::Span<const float> t, absl::Span<const float> sdf,
                        absl::Span<const float> rgb, absl::Span<const float> grasp, float beta,
                        float spacing_unit, absl::Span<const float> weights, const RayRenderGrad& g,
                        absl::Span<float> d_sdf, absl::Span<float> d_rgb,
                        absl::Span<float> d_grasp) {
  const size_t n = t.size();
  // Scratch for the recomputed forward terms: the stack up to kMaxRaySamples, the heap beyond.
  alignas(64) float stack[4 * kMaxRaySamples];
  std::vector<float> heap;
  float* scratch = stack;
  if (n > static_cast<size_t>(kMaxRaySamples)) {
    heap.resize(4 * n);
    scratch = heap.data();
  }
  const internal::CompositeGrad grad = {g.depth, {g.rgb[0], g.rgb[1], g.rgb[2]}, g.graspness};
  return internal::ActiveVolumeKernels().render_backward(
      t.data(), sdf.data(), rgb.empty() ? nullptr : rgb.data(),
      grasp.empty() ? nullptr : grasp.data(), n, beta, spacing_unit, weights.data(), grad,
      d_sdf.data(), OrNull(d_rgb), OrNull(d_grasp), scratch);
}

}  // namespace ngf::render
