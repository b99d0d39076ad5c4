// The decoder's dense products and head activations for the per-ISA kernels (tile and folded
// kernels): register-blocked for the ISA's native vector width, no packing, bias and ReLU fused.
// Include only from a kernel source (defines code inside the ISA namespace).
#ifndef NGF_SRC_FIELD_KERNELS_DECODER_MATH_H_
#define NGF_SRC_FIELD_KERNELS_DECODER_MATH_H_

#include "core/kernel_simd.h"
#include "field/kernels/field_kernels.h"

namespace ngf::field::internal::NGF_ISA_NS {

using namespace ::ngf::simd::NGF_ISA_NS;  // NOLINT(build/namespaces)

inline constexpr int kH = MlpLayout::kHidden;
inline constexpr int kHP = kParts16;  // native vectors per hidden column
static_assert(kH == 16);

// Samples per register block of a dense layer: as many accumulators as the register file
// holds with room for the weight column (32 zmm with AVX-512, 16 ymm / xmm otherwise).
inline constexpr int kDenseBlock = kBytes == 64 ? 8 : (kBytes == 32 ? 4 : 2);

// Loads / stores the 16 floats at p as kHP native vectors.
NGF_KERNEL_INLINE void Load16(const float* p, VF (&v)[kHP]) {
  for (int q = 0; q < kHP; ++q) v[q] = Load(p + q * kLanes);
}
NGF_KERNEL_INLINE void Store16(float* p, const VF (&v)[kHP]) {
  for (int q = 0; q < kHP; ++q) Store(p + q * kLanes, v[q]);
}

// y_j = relu(W·x_j + b) (kMasked false) or y_j = mask_j > 0 ? W·x_j : 0 (kMasked true, b
// ignored: the ReLU backward of the layer whose output is `mask`); W is 16 × kIn column-major,
// x kIn × n and y, mask 16 × n sample-major. The mask is loaded unconditionally and applied as a
// bitwise select (kernel_simd.h: the GCC 12 masked-load miscompile).
template <int kIn, bool kMasked>
NGF_KERNEL_INLINE void DenseLayer(const float* w, const float* b, const float* x, const float* mask,
                                  float* y, int n) {
  VF bias[kHP];
  for (int q = 0; q < kHP; ++q) bias[q] = kMasked ? Zero() : Load(b + q * kLanes);
  auto finish = [&](const VF(&a)[kHP], int j) {
    VF out[kHP];
    for (int q = 0; q < kHP; ++q) {
      out[q] = kMasked ? KeepIf(Load(mask + j * kH + q * kLanes) > 0.0f, a[q]) : Relu(a[q]);
    }
    Store16(y + j * kH, out);
  };
  constexpr int kB = kDenseBlock;
  int j = 0;
  for (; j + kB <= n; j += kB) {
    VF a[kB][kHP];
    for (int s = 0; s < kB; ++s) {
      for (int q = 0; q < kHP; ++q) a[s][q] = bias[q];
    }
    const float* xj = x + j * kIn;
    for (int c = 0; c < kIn; ++c) {
      VF wc[kHP];
      Load16(w + c * kH, wc);
      for (int s = 0; s < kB; ++s) {
        const VF xs = Splat(xj[s * kIn + c]);
        for (int q = 0; q < kHP; ++q) a[s][q] = Fma(wc[q], xs, a[s][q]);
      }
    }
    for (int s = 0; s < kB; ++s) finish(a[s], j + s);
  }
  for (; j < n; ++j) {
    VF a[kHP];
    for (int q = 0; q < kHP; ++q) a[q] = bias[q];
    for (int c = 0; c < kIn; ++c) {
      const VF xs = Splat(x[j * kIn + c]);
      for (int q = 0; q < kHP; ++q) a[q] = Fma(Load(w + c * kH + q * kLanes), xs, a[q]);
    }
    finish(a, j);
  }
}

// Row r of the K × 16 column-major W3 as kHP vectors.
template <int K>
NGF_KERNEL_INLINE void W3Rows(const float* w3, VF (&rows)[K][kHP]) {
  for (int r = 0; r < K; ++r) {
    float row[kH];
    for (int c = 0; c < kH; ++c) row[c] = w3[c * K + r];
    Load16(row, rows[r]);
  }
}

// out_j = W3·h2_j + b3 (K dot products of 16 per sample).
template <int K>
NGF_KERNEL_INLINE void OutputLayer(const float* w3, const float* b3, const float* h2, float* out,
                                   int n) {
  VF rows[K][kHP];
  W3Rows<K>(w3, rows);
  for (int j = 0; j < n; ++j) {
    VF hj[kHP];
    Load16(h2 + j * kH, hj);
    for (int r = 0; r < K; ++r) {
      VF acc = rows[r][0] * hj[0];
      for (int q = 1; q < kHP; ++q) acc = Fma(rows[r][q], hj[q], acc);
      out[j * K + r] = b3[r] + ReduceAdd(acc);
    }
  }
}

// The head's activation in place on `count` floats.
NGF_KERNEL_INLINE void Activate(int activation, float* y, int count) {
  if (activation == kTanh) {
    MapInPlace(y, count, [](VF v) { return Tanh(v); });
  } else if (activation == kLogistic) {
    MapInPlace(y, count, [](VF v) { return Logistic(v); });
  }
}

}  // namespace ngf::field::internal::NGF_ISA_NS

#endif  // NGF_SRC_FIELD_KERNELS_DECODER_MATH_H_
