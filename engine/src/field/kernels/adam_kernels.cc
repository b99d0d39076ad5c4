// The sparse Adam plane updates for one ISA (compiled once per kernel ISA, see
// field_kernels.h). The update uses no FMA: every operation is the correctly rounded IEEE one
// of the per-element formula (sparse_adam.h), so each ISA equals the scalar formula bit for bit.
#include "core/kernel_simd.h"
#include "field/kernels/field_kernels.h"
#include "field/kernels/stamp_scan.h"

namespace ngf::field::internal::NGF_ISA_NS {
namespace {

using namespace ::ngf::simd::NGF_ISA_NS;  // NOLINT(build/namespaces)

constexpr int kCP = kParts32;

// Prefetch distance (texels) of the plane updates.
constexpr uint32_t kPrefetchTexels = 4;

// Prefetches one texel's kChannels floats (two 64-byte lines) for writing (kWrite 1) or reading.
template <int kWrite>
NGF_KERNEL_INLINE void PrefetchTexel(const float* t) {
  static_assert(kChannels == 32);
  __builtin_prefetch(t, kWrite, 3);
  __builtin_prefetch(t + 16, kWrite, 3);
}

// Prefetches texel o's parameters and both moments for writing.
NGF_KERNEL_INLINE void PrefetchState(float* p, float* m, float* v, size_t o) {
  PrefetchTexel<1>(p + o);
  PrefetchTexel<1>(m + o);
  PrefetchTexel<1>(v + o);
}

// m ← β1·m + (1−β1)·g;  v ← β2·v + (1−β2)·g²;  p ← p − step·m / (√v / √bc2 + ε).
NGF_KERNEL_INLINE void UpdateTexel(float* p, float* m, float* v, const VF (&g)[kCP],
                                   const AdamConsts& k) {
  const VF b1 = Splat(k.beta1), c1 = Splat(1.0f - k.beta1);
  const VF b2 = Splat(k.beta2), c2 = Splat(1.0f - k.beta2);
  const VF bc2 = Splat(k.sqrt_bc2), eps = Splat(k.eps), step = Splat(k.step_size);
  for (int q = 0; q < kCP; ++q) {
    const int o = q * kLanes;
    const VF mq = b1 * Load(m + o) + c1 * g[q];
    const VF vq = b2 * Load(v + o) + c2 * (g[q] * g[q]);
    Store(m + o, mq);
    Store(v + o, vq);
    Store(p + o, Load(p + o) - step * (mq / (Sqrt(vq) / bc2 + eps)));
  }
}

void UpdateList(const uint32_t* list, size_t count, float* p, float* m, float* v, const float* g,
                const AdamConsts& k) {
  for (size_t i = 0; i < count; ++i) {
    if (i + kPrefetchTexels < count) {
      const size_t o = size_t{list[i + kPrefetchTexels]} * kChannels;
      PrefetchState(p, m, v, o);
      PrefetchTexel<0>(g + o);
    }
    const size_t base = size_t{list[i]} * kChannels;
    VF gt[kCP];
    for (int q = 0; q < kCP; ++q) gt[q] = Load(g + base + q * kLanes);
    UpdateTexel(p + base, m + base, v + base, gt, k);
  }
}

void UpdateRange(const StampedGrad* parts, int num_parts, uint32_t lo, uint32_t hi, float* p,
                 float* m, float* v, const AdamConsts& k) {
  // The touched texels of a chunk in a local list, then the updates with the next texels'
  // lines prefetched (the hardware prefetcher does not follow the sparse pattern over the
  // arrays).
  constexpr uint32_t kChunk = 2048;
  uint32_t list[kChunk + kScanSlack];
  for (uint32_t clo = lo; clo < hi; clo += kChunk) {
    const uint32_t chi = hi - clo < kChunk ? hi : clo + kChunk;
    const uint32_t count = ScanStamps(parts, num_parts, clo, chi, list);
    for (uint32_t i = 0; i < count; ++i) {
      if (i + kPrefetchTexels < count) {
        const size_t o = size_t{list[i + kPrefetchTexels]} * kChannels;
        PrefetchState(p, m, v, o);
        for (int s = 0; s < num_parts; ++s) PrefetchTexel<0>(parts[s].grad + o);
      }
      const uint32_t t = list[i];
      const size_t base = size_t{t} * kChannels;
      // The parts in order, as Reduce sums them; a part that did not touch t adds zeros (a
      // masked load: its stale or never-written accumulators are not read), which can only
      // change the sign of a zero sum.
      VF g[kCP];
      for (int q = 0; q < kCP; ++q) g[q] = Zero();
      for (int s = 0; s < num_parts; ++s) {
        const bool touched = parts[s].stamp[t] == parts[s].epoch;
        for (int q = 0; q < kCP; ++q) g[q] += LoadIf(touched, parts[s].grad + base + q * kLanes);
      }
      UpdateTexel(p + base, m + base, v + base, g, k);
    }
  }
}

}  // namespace

extern const AdamKernels kAdamKernels;
const AdamKernels kAdamKernels = {NGF_ISA_NAME, UpdateList, UpdateRange};

}  // namespace ngf::field::internal::NGF_ISA_NS
