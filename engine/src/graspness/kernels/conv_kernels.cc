// The graspness network's convolution rows for one ISA (compiled once per kernel ISA, see
// conv_kernels.h): a register-blocked sum over taps, a few output channels × two native vectors
// of pixels in accumulators, each input vector loaded once per tap and multiplied by a broadcast
// weight per output channel.
#include "graspness/kernels/conv_kernels.h"

#include "core/kernel_simd.h"

namespace ngf::graspness::internal::NGF_ISA_NS {
namespace {

using namespace ::ngf::simd::NGF_ISA_NS;  // NOLINT(build/namespaces)

// The register block: kCo output channels × kVectors native vectors of pixels. AVX-512 (32
// registers): 8 × 2 = 16 accumulators, 2 input loads and 8 broadcasts per 16 FMAs. AVX2 and SSE2
// (16 registers): 4 × 2 = 8 accumulators, 2 loads and 4 broadcasts per 8 FMAs (8 × 1 would need
// 9 loads per 8 FMAs, and the loads bound it).
constexpr int kVectors = 2;
constexpr int kCo = kLanes == 16 ? 8 : 4;
constexpr int kChunk = kVectors * kLanes;
static_assert(kChunk <= kMaxConvChunk && kMaxConvChunk % kChunk == 0);
static_assert(kConvCoBlock % kCo == 0);

void ConvRowKernel(const ConvRow& a) {
  for (int co0 = 0; co0 < a.cout; co0 += kCo) {
    const float* wb = a.weights + co0;
    const int nco = a.cout - co0 < kCo ? a.cout - co0 : kCo;
    for (int x0 = 0; x0 < a.width; x0 += kChunk) {
      VF acc[kCo][kVectors];
#pragma GCC unroll 8
      for (int c = 0; c < kCo; ++c) {
        const VF b = Splat(a.bias[co0 + c]);
#pragma GCC unroll 2
        for (int v = 0; v < kVectors; ++v) acc[c][v] = b;
      }
      for (int k = 0; k < a.k_count; ++k) {
        const float* src = a.in[k] + x0;
        VF x[kVectors];
#pragma GCC unroll 2
        for (int v = 0; v < kVectors; ++v) x[v] = Load(src + v * kLanes);
        const float* w = wb + static_cast<long>(k) * a.co_stride;
#pragma GCC unroll 8
        for (int c = 0; c < kCo; ++c) {
          const VF wc = Splat(w[c]);
#pragma GCC unroll 2
          for (int v = 0; v < kVectors; ++v) acc[c][v] = Fma(wc, x[v], acc[c][v]);
        }
      }
      for (int c = 0; c < nco; ++c) {
        float* dst = a.out[co0 + c] + x0;
#pragma GCC unroll 2
        for (int v = 0; v < kVectors; ++v) {
          Store(dst + v * kLanes, a.relu ? Relu(acc[c][v]) : acc[c][v]);
        }
      }
    }
  }
}

void HeadOutput(const float* y0, const float* y1, const float* y2, int n, float* graspness,
                float* objectness) {
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    Store(graspness + i, Logistic(Load(y0 + i)));
    Store(objectness + i, Logistic(Load(y2 + i) - Load(y1 + i)));
  }
  if (i < n) {  // the tail through zero-padded vectors
    float t0[kLanes] = {}, t1[kLanes] = {}, t2[kLanes] = {}, g[kLanes], o[kLanes];
    for (int k = 0; i + k < n; ++k) {
      t0[k] = y0[i + k];
      t1[k] = y1[i + k];
      t2[k] = y2[i + k];
    }
    Store(g, Logistic(Load(t0)));
    Store(o, Logistic(Load(t2) - Load(t1)));
    for (int k = 0; i + k < n; ++k) {
      graspness[i + k] = g[k];
      objectness[i + k] = o[k];
    }
  }
}

}  // namespace

extern const ConvKernels kConvKernels;
const ConvKernels kConvKernels = {NGF_ISA_NAME, ConvRowKernel, HeadOutput};

}  // namespace ngf::graspness::internal::NGF_ISA_NS
