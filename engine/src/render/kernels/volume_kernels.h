// Volume rendering of one ray (volume.h), compiled once per kernel ISA (ngf/core/cpu.h) and
// called through a table chosen at run time. Internal to the render module; plain pointers
// only, no Eigen (see core/kernel_simd.h).
#ifndef NGF_SRC_RENDER_KERNELS_VOLUME_KERNELS_H_
#define NGF_SRC_RENDER_KERNELS_VOLUME_KERNELS_H_

#include <cstddef>

namespace ngf::render::internal {

// The composite of one ray (RayRender's fields).
struct Composite {
  float depth, rgb[3], graspness, weight_sum;
};
// dL/d(depth, colour, graspness) of one ray.
struct CompositeGrad {
  float depth, rgb[3], graspness;
};

struct VolumeKernels {
  const char* isa;
  // The composite of n samples with the given weights; rgb (3n) and grasp (n) may be null.
  Composite (*composite)(const float* t, const float* weights, const float* rgb, const float* grasp,
                         size_t n);
  // Weights of n samples (volume.h) into `weights`, then the composite.
  Composite (*render)(const float* t, const float* sdf, const float* rgb, const float* grasp,
                      size_t n, float beta, float spacing_unit, float* weights);
  // The backward pass of render; d_rgb / d_grasp written when rgb / grasp are non-null.
  // scratch: 4n floats. Returns dL/dβ.
  float (*render_backward)(const float* t, const float* sdf, const float* rgb, const float* grasp,
                           size_t n, float beta, float spacing_unit, const float* weights,
                           const CompositeGrad& grad, float* d_sdf, float* d_rgb, float* d_grasp,
                           float* scratch);
};

const VolumeKernels& ActiveVolumeKernels();

}  // namespace ngf::render::internal

#endif  // NGF_SRC_RENDER_KERNELS_VOLUME_KERNELS_H_
