// FieldGradients' kernels for one ISA (compiled once per kernel ISA, see field_kernels.h): the
// sorted scan of the touched texels and the texel adds of Reduce.
#include "core/kernel_simd.h"
#include "field/kernels/field_kernels.h"
#include "field/kernels/stamp_scan.h"

namespace ngf::field::internal::NGF_ISA_NS {
namespace {

using namespace ::ngf::simd::NGF_ISA_NS;  // NOLINT(build/namespaces)

constexpr int kCP = kParts32;

uint32_t SortedTouched(const uint8_t* stamp, uint32_t num_texels, uint8_t epoch, uint32_t* out) {
  const StampedGrad one = {stamp, nullptr, epoch};
  return ScanStamps(&one, 1, 0, num_texels, out);
}

void AddTexels(const uint32_t* order, uint32_t begin, uint32_t end, const uint8_t* fresh,
               const float* src, float* dst) {
  for (uint32_t i = begin; i < end; ++i) {
    const uint32_t t = order[i];
    const size_t o = size_t{t} * kChannels;
    // fresh: 0 + g, as when accumulating into zeroed storage (a masked load: dst's stale or
    // never-written values are not read).
    const bool keep = !fresh[t];
    for (int q = 0; q < kCP; ++q) {
      const VF d = LoadIf(keep, dst + o + q * kLanes);
      Store(dst + o + q * kLanes, d + Load(src + o + q * kLanes));
    }
  }
}

}  // namespace

extern const GradientKernels kGradientKernels;
const GradientKernels kGradientKernels = {NGF_ISA_NAME, SortedTouched, AddTexels};

}  // namespace ngf::field::internal::NGF_ISA_NS
