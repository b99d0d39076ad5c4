// Native SIMD vectors for the kernel sources that are compiled once per kernel ISA
// (ngf_add_kernels in cmake/NgfKernels.cmake; see ngf/core/cpu.h for the ISAs).
//
// A kernel source defines everything inside `namespace … ::NGF_ISA_NS` (generic, avx2 or
// avx512, set by the build), so each ISA's copy has its own symbols and the linker can never
// merge an AVX-512 function into code that runs on an AVX2 CPU. For the same reason a kernel
// source must not include Eigen or instantiate any other template or inline function outside its
// ISA namespace (std::min on scalars aside, which is always inlined): tests/isa_isolation_test.sh
// checks the objects and the linked binaries for such leaks.
//
// Vectors are GCC/Clang vector extensions of the ISA's native width (64 bytes with AVX-512, 32
// with AVX2, 16 otherwise: SSE2 on x86-64, NEON on AArch64, scalar code where the target has no
// SIMD), so every operation maps to single instructions. Wider logical vectors (16 hidden units,
// 32 channels) are arrays of kParts16 / kParts32 native vectors with fully unrolled loops over
// the parts; a struct wrapper or a 64-byte vector type on a narrower ISA compiles to stack
// traffic with GCC 12 (measured 4–70× slower), so the kernels do not use one.
//
// Robust by construction against a GCC 12 miscompile: at -O3 with AVX or AVX2, GCC 12.2
// if-converts `y[i] = mask[i] > 0 ? a[i] : 0` in a loop whose 16-float rows are vectorised as
// two 8-float halves into masked loads (vmaskmovps) of `a` and gives the second half's load the
// first half's mask, so upper-half values are zeroed wherever the lower half's mask is off (the
// reduced reproducer is in docs/KERNELS.md). The rule here: the compiler never gets a load under
// a condition to if-convert. Values are loaded unconditionally and combined with Select (a
// bitwise blend of two values already in registers), or loaded with LoadIf, an explicit masked
// load instruction whose mask this code computes for each native vector; there is no scalar
// `cond ? a[i] : 0` loop for the vectoriser. The build uses -ffp-contract=off, so FMA happens
// only where Fma says so and every ISA's result is deterministic.
#ifndef NGF_SRC_CORE_KERNEL_SIMD_H_
#define NGF_SRC_CORE_KERNEL_SIMD_H_

#ifndef NGF_ISA_NS
#error "kernel_simd.h is for kernel sources compiled once per ISA (ngf_add_kernels)"
#endif

#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
// GCC 12 reports false -Wmaybe-uninitialized warnings inside its own avx512fintrin.h
// (_mm512_undefined_* operands of inlined intrinsics, GCC bug 105593, fixed in GCC 13); the
// warning is attributed to the header's lines, so it is silenced for the header alone.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#else
#include <immintrin.h>
#endif
#endif
#if defined(__ARM_NEON) && defined(__aarch64__)
#include <arm_neon.h>
#endif

#define NGF_KERNEL_INLINE inline __attribute__((always_inline))
#define NGF_KERNEL_STR2(x) #x
#define NGF_KERNEL_STR(x) NGF_KERNEL_STR2(x)
// "generic", "avx2" or "avx512": the ISA this copy of a kernel source is compiled for.
#define NGF_ISA_NAME NGF_KERNEL_STR(NGF_ISA_NS)

namespace ngf::simd::NGF_ISA_NS {

#if defined(__AVX512F__)
#define NGF_SIMD_BYTES 64
#elif defined(__AVX2__)
#define NGF_SIMD_BYTES 32
#else
#define NGF_SIMD_BYTES 16
#endif
inline constexpr int kBytes = NGF_SIMD_BYTES;
inline constexpr int kLanes = kBytes / 4;     // floats per native vector
inline constexpr int kParts16 = 16 / kLanes;  // native vectors per 16 floats
inline constexpr int kParts32 = 32 / kLanes;  // native vectors per 32 floats
static_assert(kParts16 >= 1 && 16 % kLanes == 0);

typedef float VF __attribute__((vector_size(kBytes)));
typedef int32_t VI __attribute__((vector_size(kBytes)));
// Unaligned, aliasing views for loads and stores.
typedef float VFu __attribute__((vector_size(kBytes), aligned(4), may_alias));
typedef int32_t VIu __attribute__((vector_size(kBytes), aligned(4), may_alias));

NGF_KERNEL_INLINE VF Load(const float* p) { return *reinterpret_cast<const VFu*>(p); }
NGF_KERNEL_INLINE void Store(float* p, VF v) { *reinterpret_cast<VFu*>(p) = v; }
// Broadcast. Not `VF{} + x`: 0 + x is no identity in IEEE arithmetic (−0 + 0 = +0), so the
// compiler would emit a scalar add before every broadcast.
NGF_KERNEL_INLINE VF Splat(float x) {
#if defined(__AVX512F__)
  return reinterpret_cast<VF>(_mm512_set1_ps(x));
#elif defined(__AVX__)
  return reinterpret_cast<VF>(_mm256_set1_ps(x));
#elif defined(__SSE__)
  return reinterpret_cast<VF>(_mm_set1_ps(x));
#else
  return x - VF{};  // x − (+0) = x exactly, −0 included
#endif
}
NGF_KERNEL_INLINE VF Zero() { return VF{}; }
NGF_KERNEL_INLINE VI SplatI(int32_t x) { return VI{} + x; }

NGF_KERNEL_INLINE VI AsInt(VF v) { return reinterpret_cast<VI>(v); }
NGF_KERNEL_INLINE VF AsFloat(VI v) { return reinterpret_cast<VF>(v); }

// mask ? a : b per lane, mask lanes all ones or all zeros (a comparison result).
NGF_KERNEL_INLINE VF Select(VI mask, VF a, VF b) {
  return AsFloat((AsInt(a) & mask) | (AsInt(b) & ~mask));
}
// mask ? a : 0.
NGF_KERNEL_INLINE VF KeepIf(VI mask, VF a) { return AsFloat(AsInt(a) & mask); }
// The lanes of a bool, all ones or all zeros.
NGF_KERNEL_INLINE VI MaskOf(bool b) { return SplatI(-static_cast<int32_t>(b)); }

// keep ? Load(p) : 0, where p is always valid memory. With AVX-512 and AVX2 an explicit masked
// load (vmovups{z} with a k mask, vmaskmovps with this vector's own mask): when keep is false
// the lanes are not read, so a cold line does not stall the pipeline (the gradient scatter's
// first touch of a stale texel). Otherwise an unconditional load and a bitwise select.
NGF_KERNEL_INLINE VF LoadIf(bool keep, const float* p) {
#if defined(__AVX512F__)
  const __mmask16 m = static_cast<__mmask16>(-static_cast<int>(keep));
  return reinterpret_cast<VF>(_mm512_maskz_loadu_ps(m, p));
#elif defined(__AVX2__)
  return reinterpret_cast<VF>(_mm256_maskload_ps(p, _mm256_set1_epi32(-static_cast<int>(keep))));
#else
  return KeepIf(MaskOf(keep), Load(p));
#endif
}

// a·b + c: one rounding with FMA hardware (AVX2, AVX-512), two without.
NGF_KERNEL_INLINE VF Fma(VF a, VF b, VF c) {
#if defined(__AVX512F__)
  return reinterpret_cast<VF>(_mm512_fmadd_ps(
      reinterpret_cast<__m512>(a), reinterpret_cast<__m512>(b), reinterpret_cast<__m512>(c)));
#elif defined(__FMA__) && defined(__AVX__)
  return reinterpret_cast<VF>(_mm256_fmadd_ps(
      reinterpret_cast<__m256>(a), reinterpret_cast<__m256>(b), reinterpret_cast<__m256>(c)));
#else
  return a * b + c;
#endif
}

// Per-lane max(a, 0) that keeps NaN (a NaN input is not hidden as 0): a < 0 is false for NaN.
NGF_KERNEL_INLINE VF Relu(VF a) { return Select(a < 0.0f, Zero(), a); }
// Clamps to [lo, hi]; NaN stays NaN (both comparisons are false).
NGF_KERNEL_INLINE VF Clamp(VF a, float lo, float hi) {
  a = Select(a < lo, Splat(lo), a);
  return Select(a > hi, Splat(hi), a);
}

NGF_KERNEL_INLINE VF Sqrt(VF v) {
#if defined(__AVX512F__)
  return reinterpret_cast<VF>(_mm512_sqrt_ps(reinterpret_cast<__m512>(v)));
#elif defined(__AVX__)
  return reinterpret_cast<VF>(_mm256_sqrt_ps(reinterpret_cast<__m256>(v)));
#elif defined(__SSE2__)
  return reinterpret_cast<VF>(_mm_sqrt_ps(reinterpret_cast<__m128>(v)));
#elif defined(__ARM_NEON) && defined(__aarch64__)
  return reinterpret_cast<VF>(vsqrtq_f32(reinterpret_cast<float32x4_t>(v)));
#else
  VF r;
  for (int i = 0; i < kLanes; ++i) r[i] = __builtin_sqrtf(v[i]);
  return r;
#endif
}

// Sum of the lanes by a fixed tree (halves, then quarters, …): log2(kLanes) shuffles and adds.
NGF_KERNEL_INLINE float ReduceAdd(VF v) {
#if NGF_SIMD_BYTES == 64
  v += __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7);
  v += __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11);
  v += __builtin_shufflevector(v, v, 2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13);
  v += __builtin_shufflevector(v, v, 1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14);
#elif NGF_SIMD_BYTES == 32
  v += __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3);
  v += __builtin_shufflevector(v, v, 2, 3, 0, 1, 6, 7, 4, 5);
  v += __builtin_shufflevector(v, v, 1, 0, 3, 2, 5, 4, 7, 6);
#else
  v += __builtin_shufflevector(v, v, 2, 3, 0, 1);
  v += __builtin_shufflevector(v, v, 1, 0, 3, 2);
#endif
  return v[0];
}

// e^x within 2 ulp of the correctly rounded value: +inf above 88.72, 0 below −103.9 (the float
// range, subnormals included), NaN for NaN. Range reduction x = n·ln2 + r, |r| ≤ ln2/2 (ln2
// split in two so that n·ln2 is exact), the degree-7 Taylor polynomial of e^r (truncation
// r⁸/8! < 6e-9 relative), then two factors 2^⌊n/2⌋·2^(n − ⌊n/2⌋) built from exponent bits, both
// normal for every n in [−150, 128].
NGF_KERNEL_INLINE VF Exp(VF x) {
  const VF xc = Clamp(x, -103.9f, 88.7228f);
  // n = round(x / ln2) by the 1.5·2²³ shifter (exact for |n| < 2²²).
  const VF shifter = Splat(12582912.0f);
  const VF t = xc * Splat(1.44269504088896341f) + shifter;
  const VF n = t - shifter;
  const VI ni = AsInt(t) - AsInt(shifter);
  VF r = xc - n * Splat(0.693359375f);  // ln2 high part: 9 bits, so n·hi is exact
  r = r - n * Splat(-2.12194440e-4f);   // ln2 − hi
  VF p = Splat(1.0f / 5040);
  p = p * r + Splat(1.0f / 720);
  p = p * r + Splat(1.0f / 120);
  p = p * r + Splat(1.0f / 24);
  p = p * r + Splat(1.0f / 6);
  p = p * r + Splat(0.5f);
  p = p * r + Splat(1.0f);
  p = p * r + Splat(1.0f);
  const VI n1 = ni >> 1, n2 = ni - n1;
  VF e = (p * AsFloat((n1 + 127) << 23)) * AsFloat((n2 + 127) << 23);
  e = Select(x > 88.7228f, Splat(__builtin_inff()), e);
  e = Select(x < -103.9f, Zero(), e);
  return Select(x != x, x, e);
}

// tanh(x) within a few ulp: the odd Taylor polynomial to x⁹ for |x| < 0.25 (truncation
// < 1e-8 relative), 1 − 2/(e^{2|x|} + 1) above (|x| clamped to 44, where that rounds to 1), the
// sign restored.
NGF_KERNEL_INLINE VF Tanh(VF x) {
  const VI sign = AsInt(x) & SplatI(INT32_MIN);
  const VF ax = AsFloat(AsInt(x) & SplatI(INT32_MAX));
  const VF big = Splat(1.0f) - Splat(2.0f) / (Exp(Splat(2.0f) * Clamp(ax, 0.0f, 44.0f)) + 1.0f);
  const VF x2 = ax * ax;
  VF small = Splat(62.0f / 2835);
  small = small * x2 - Splat(17.0f / 315);
  small = small * x2 + Splat(2.0f / 15);
  small = small * x2 - Splat(1.0f / 3);
  small = (small * x2) * ax + ax;
  const VF mag = Select(ax < 0.25f, small, big);
  return Select(x != x, x, AsFloat(AsInt(mag) | sign));
}

// 1 / (1 + e^{−x}); 0 for x below about −88 (e^{−x} = +inf), 1 above about 17.
NGF_KERNEL_INLINE VF Logistic(VF x) { return Splat(1.0f) / (Splat(1.0f) + Exp(-x)); }

// Applies `fn` (VF → VF) to n floats at p in place: whole vectors, then the tail through a
// zero-padded vector (no access beyond p + n).
template <typename Fn>
NGF_KERNEL_INLINE void MapInPlace(float* p, int n, Fn fn) {
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) Store(p + i, fn(Load(p + i)));
  if (i < n) {
    float tmp[kLanes] = {};
    for (int k = 0; i + k < n; ++k) tmp[k] = p[i + k];
    const VF v = fn(Load(tmp));
    Store(tmp, v);
    for (int k = 0; i + k < n; ++k) p[i + k] = tmp[k];
  }
}

}  // namespace ngf::simd::NGF_ISA_NS

#endif  // NGF_SRC_CORE_KERNEL_SIMD_H_
