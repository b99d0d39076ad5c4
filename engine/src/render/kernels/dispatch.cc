// The render module's kernel table for the active ISA.
#include "core/kernel_dispatch.h"
#include "render/kernels/volume_kernels.h"

namespace ngf::render::internal {

NGF_DECLARE_KERNEL_TABLE(VolumeKernels, kVolumeKernels)

const VolumeKernels& ActiveVolumeKernels() { return NGF_ACTIVE_KERNEL_TABLE(kVolumeKernels); }

}  // namespace ngf::render::internal

namespace ngf::render {

Isa KernelIsa() { return *ParseIsa(internal::ActiveVolumeKernels().isa); }

}  // namespace ngf::render
