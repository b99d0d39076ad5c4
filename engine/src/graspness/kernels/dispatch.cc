// The graspness module's kernel table for the active ISA.
#include "core/kernel_dispatch.h"
#include "graspness/kernels/conv_kernels.h"

namespace ngf::graspness::internal {

NGF_DECLARE_KERNEL_TABLE(ConvKernels, kConvKernels)

const ConvKernels& ActiveConvKernels() { return NGF_ACTIVE_KERNEL_TABLE(kConvKernels); }

}  // namespace ngf::graspness::internal
