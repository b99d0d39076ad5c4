// The field module's kernel tables for the active ISA.
#include "core/kernel_dispatch.h"
#include "field/kernels/field_kernels.h"

namespace ngf::field::internal {

NGF_DECLARE_KERNEL_TABLE(TileKernels, kTileKernels)
NGF_DECLARE_KERNEL_TABLE(GradientKernels, kGradientKernels)
NGF_DECLARE_KERNEL_TABLE(FoldedKernels, kFoldedKernels)
NGF_DECLARE_KERNEL_TABLE(AdamKernels, kAdamKernels)

const TileKernels& ActiveTileKernels() { return NGF_ACTIVE_KERNEL_TABLE(kTileKernels); }
const GradientKernels& ActiveGradientKernels() { return NGF_ACTIVE_KERNEL_TABLE(kGradientKernels); }
const FoldedKernels& ActiveFoldedKernels() { return NGF_ACTIVE_KERNEL_TABLE(kFoldedKernels); }
const AdamKernels& ActiveAdamKernels() { return NGF_ACTIVE_KERNEL_TABLE(kAdamKernels); }

}  // namespace ngf::field::internal

namespace ngf::field {

Isa KernelIsa() { return *ParseIsa(internal::ActiveTileKernels().isa); }

}  // namespace ngf::field
