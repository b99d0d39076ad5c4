// Finding the touched texels of gradient accumulators from their epoch stamps, for the per-ISA
// kernels (FieldGradients' sorted scan, the fused sparse Adam step). Include only from a kernel
// source (defines code inside the ISA namespace).
#ifndef NGF_SRC_FIELD_KERNELS_STAMP_SCAN_H_
#define NGF_SRC_FIELD_KERNELS_STAMP_SCAN_H_

#include <cstring>

#include "core/kernel_simd.h"
#include "field/kernels/field_kernels.h"

namespace ngf::field::internal::NGF_ISA_NS {

using namespace ::ngf::simd::NGF_ISA_NS;  // NOLINT(build/namespaces)

// For every 8-bit mask: the positions of its set bits, lowest first (the rest 0), and their
// count. 2 KB, a compile-time constant.
struct BitPositions {
  uint8_t pos[256][8];
  uint8_t count[256];
};
inline constexpr BitPositions MakeBitPositions() {
  BitPositions t{};
  for (int m = 0; m < 256; ++m) {
    int k = 0;
    for (int b = 0; b < 8; ++b) {
      if (m & (1 << b)) t.pos[m][k++] = static_cast<uint8_t>(b);
    }
    t.count[m] = static_cast<uint8_t>(k);
  }
  return t;
}
inline constexpr BitPositions kBitPositions = MakeBitPositions();

// Appends base + b for each set bit b of the 8-bit mask m to out[count…] (8 entries are always
// written: out needs kScanSlack entries beyond the last match) and returns the new count.
NGF_KERNEL_INLINE uint32_t AppendBits(uint32_t m, uint32_t base, uint32_t* out, uint32_t count) {
  const uint8_t* pos = kBitPositions.pos[m];
  for (int k = 0; k < 8; ++k) out[count + k] = base + pos[k];
  return count + kBitPositions.count[m];
}

// Bit i set iff byte i of the 8 stamps at s (little-endian) equals the epoch: zero bytes of
// s ^ epoch found exactly (no borrow false positives), then the 8 high bits gathered into one
// byte by a multiply whose partial products never overlap.
NGF_KERNEL_INLINE uint32_t MatchMask8(const uint8_t* s, uint8_t epoch) {
  uint64_t w;
  std::memcpy(&w, s, 8);
  const uint64_t x = w ^ (uint64_t{epoch} * 0x0101010101010101ull);
  const uint64_t low7 = 0x7f7f7f7f7f7f7f7full;
  const uint64_t zero = ~(((x & low7) + low7) | x | low7);  // 0x80 in each zero byte
  return static_cast<uint32_t>(((zero >> 7) * 0x0102040810204080ull) >> 56);
}

// Writes every t in [lo, hi) whose stamp equals its epoch in any of parts[0, num_parts), in
// increasing order, to out and returns how many; out needs room for (hi − lo) + kScanSlack.
NGF_KERNEL_INLINE uint32_t ScanStamps(const StampedGrad* parts, int num_parts, uint32_t lo,
                                      uint32_t hi, uint32_t* out) {
  uint32_t count = 0, t = lo;
#if defined(__AVX512BW__) && defined(__AVX512VL__)
  const __m512i step = _mm512_set1_epi32(16);
  __m512i idx =
      _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(lo)),
                       _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
  for (; t + 16 <= hi; t += 16) {
    __mmask16 mask = 0;
    for (int k = 0; k < num_parts; ++k) {
      const __m128i st = _mm_loadu_si128(reinterpret_cast<const __m128i*>(parts[k].stamp + t));
      mask |= _mm_cmpeq_epi8_mask(st, _mm_set1_epi8(static_cast<char>(parts[k].epoch)));
    }
    _mm512_mask_compressstoreu_epi32(out + count, mask, idx);
    count += static_cast<uint32_t>(__builtin_popcount(mask));
    idx = _mm512_add_epi32(idx, step);
  }
#elif defined(__AVX2__)
  for (; t + 32 <= hi; t += 32) {
    uint32_t mask = 0;
    for (int k = 0; k < num_parts; ++k) {
      const __m256i st = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(parts[k].stamp + t));
      const __m256i eq = _mm256_cmpeq_epi8(st, _mm256_set1_epi8(static_cast<char>(parts[k].epoch)));
      mask |= static_cast<uint32_t>(_mm256_movemask_epi8(eq));
    }
    for (uint32_t b = 0; b < 4; ++b)
      count = AppendBits((mask >> (8 * b)) & 0xff, t + 8 * b, out, count);
  }
#endif
  for (; t + 8 <= hi; t += 8) {
    uint32_t mask = 0;
    for (int k = 0; k < num_parts; ++k) mask |= MatchMask8(parts[k].stamp + t, parts[k].epoch);
    count = AppendBits(mask, t, out, count);
  }
  for (; t < hi; ++t) {
    bool any = false;
    for (int k = 0; k < num_parts; ++k) any |= parts[k].stamp[t] == parts[k].epoch;
    out[count] = t;
    count += any;
  }
  return count;
}

}  // namespace ngf::field::internal::NGF_ISA_NS

#endif  // NGF_SRC_FIELD_KERNELS_STAMP_SCAN_H_
