// The tile kernels of NeuralGraspnessField::Forward / Backward for one ISA (compiled once per
// kernel ISA, see field_kernels.h): bilinear corners, the plane gather, the decoder forward and
// backward, the head activations and the gradient scatter into the planes.
#include "core/kernel_simd.h"
#include "field/kernels/decoder_math.h"
#include "field/kernels/field_kernels.h"

namespace ngf::field::internal::NGF_ISA_NS {
namespace {

constexpr int kF = kFeatureDim;
constexpr int kC = kChannels;
constexpr int kCP = kParts32;  // native vectors per texel
static_assert(kC == 32 && kF == 64);

// Prefetch distance (samples) of the plane gathers and gradient scatters.
constexpr int kPrefetchAhead = 4;

// Prefetches the 2×2 corner texels of the plane at `t00` (row stride `stride` floats) for
// reading (kWrite 0) or writing (1): two rows of two 128-byte texels = 4 lines each.
template <int kWrite>
NGF_KERNEL_INLINE void PrefetchCorners(const float* t00, int stride) {
  for (int line = 0; line < 4; ++line) {
    __builtin_prefetch(t00 + 16 * line, kWrite, 3);
    __builtin_prefetch(t00 + stride + 16 * line, kWrite, 3);
  }
}

void ComputeCorners(const PlaneMap* maps, const double (*coord)[kMaxTile], int n, TileCorners* c) {
  for (int p = 0; p < kPlanesPerSet; ++p) {
    const PlaneMap& m = maps[p];
    const double* __restrict pu = coord[m.axis_u];
    const double* __restrict pv = coord[m.axis_v];
    float* __restrict w00 = c->w[0][p];
    float* __restrict w10 = c->w[1][p];
    float* __restrict w01 = c->w[2][p];
    float* __restrict w11 = c->w[3][p];
    uint32_t* __restrict base = c->base[p];
    // The map in locals: the stores below could alias `maps` for all the compiler knows, and
    // re-reading its fields inside the loop would keep it from vectorising.
    const double lo_u = m.lo_u, lo_v = m.lo_v, scale_u = m.scale_u, scale_v = m.scale_v;
    const double max_u = m.max_u, max_v = m.max_v;
    const int width = m.width, last_u = m.width - 2, last_v = static_cast<int>(m.max_v) - 1;
    const uint32_t offset = m.offset;
    // Branch-free over contiguous arrays (every load unconditional), so it vectorises.
    for (int j = 0; j < n; ++j) {
      double u = (pu[j] - lo_u) * scale_u;
      double v = (pv[j] - lo_v) * scale_v;
      u = u > 0 ? u : 0;
      v = v > 0 ? v : 0;
      u = u < max_u ? u : max_u;
      v = v < max_v ? v : max_v;
      int iu = static_cast<int>(u), iv = static_cast<int>(v);
      iu = iu < last_u ? iu : last_u;
      iv = iv < last_v ? iv : last_v;
      const float fu = static_cast<float>(u - iu), fv = static_cast<float>(v - iv);
      w00[j] = (1 - fu) * (1 - fv);
      w10[j] = fu * (1 - fv);
      w01[j] = (1 - fu) * fv;
      w11[j] = fu * fv;
      base[j] = offset + static_cast<uint32_t>(iv * width + iu);
    }
  }
}

void Gather(const float* data, const int* width, int n, const TileCorners& tile, float* features) {
  int stride[kPlanesPerSet];
  for (int p = 0; p < kPlanesPerSet; ++p) stride[p] = width[p] * kC;
  for (int j = 0; j < n; ++j) {
    if (j + kPrefetchAhead < n) {
      // The fine level; the coarse planes are small enough to stay cached.
      for (int p = kPlanesPerLevel; p < kPlanesPerSet; ++p) {
        PrefetchCorners<0>(data + static_cast<size_t>(tile.base[p][j + kPrefetchAhead]) * kC,
                           stride[p]);
      }
    }
    for (int level = 0; level < kLevels; ++level) {
      const float* t00[kPlanesPerLevel];
      VF w[4][kPlanesPerLevel];
      for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
        const int p = level * kPlanesPerLevel + axes;
        t00[axes] = data + static_cast<size_t>(tile.base[p][j]) * kC;
        for (int k = 0; k < 4; ++k) w[k][axes] = Splat(tile.w[k][p][j]);
      }
      float* f = features + j * kF + level * kC;
      for (int q = 0; q < kCP; ++q) {
        // Four short chains (one per corner) over the level's three planes.
        VF c[4];
        for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
          const int p = level * kPlanesPerLevel + axes;
          const float* a = t00[axes] + q * kLanes;
          const float* b = a + stride[p];
          const float* corner[4] = {a, a + kC, b, b + kC};
          for (int k = 0; k < 4; ++k) {
            c[k] = axes == 0 ? w[k][0] * Load(corner[k]) : Fma(w[k][axes], Load(corner[k]), c[k]);
          }
        }
        Store(f + q * kLanes, (c[0] + c[1]) + (c[2] + c[3]));
      }
    }
  }
}

template <int K>
void DecoderForwardK(const float* w, int n, const float* f, float* h1, float* h2, float* out) {
  DenseLayer<kF, false>(w + MlpLayout::kW1Offset, w + MlpLayout::kB1Offset, f, nullptr, h1, n);
  DenseLayer<kH, false>(w + MlpLayout::kW2Offset, w + MlpLayout::kB2Offset, h1, nullptr, h2, n);
  OutputLayer<K>(w + MlpLayout::kW3Offset, w + MlpLayout::B3Offset(K), h2, out, n);
}

void DecoderForward(const float* params, int out_dim, int n, const float* f, float* h1, float* h2,
                    float* out) {
  if (out_dim == 1) {
    DecoderForwardK<1>(params, n, f, h1, h2, out);
  } else {
    DecoderForwardK<3>(params, n, f, h1, h2, out);
  }
}

void ActivateKernel(int activation, float* y, int count) { Activate(activation, y, count); }

void ActivationGrad(int activation, const float* y, const float* g, float* dy, int count) {
  if (activation == kTanh) {
    for (int j = 0; j < count; ++j) dy[j] = g[j] * (1.0f - y[j] * y[j]);
  } else if (activation == kLogistic) {
    for (int j = 0; j < count; ++j) dy[j] = g[j] * (y[j] * (1.0f - y[j]));
  } else {
    for (int j = 0; j < count; ++j) dy[j] = g[j];
  }
}

// Columns of dW per register block in WeightGrad: 16 with AVX-512 (16 zmm), 4 with AVX2
// (8 ymm), 2 otherwise (8 xmm).
constexpr int kWeightBlock = kBytes == 64 ? 16 : (kBytes == 32 ? 4 : 2);

// dW += d·xᵀ (dW 16 × kIn column-major, d 16 × n, x kIn × n), kWeightBlock columns of dW at a
// time in registers; also db += Σ_j d_j.
template <int kIn>
void WeightGrad(const float* d, const float* x, float* dw, float* db, int n) {
  constexpr int kQ = kWeightBlock;
  static_assert(kIn % kQ == 0);
  for (int cb = 0; cb < kIn; cb += kQ) {
    VF a[kQ][kHP];
    for (int c = 0; c < kQ; ++c) Load16(dw + (cb + c) * kH, a[c]);
    for (int j = 0; j < n; ++j) {
      VF dj[kHP];
      Load16(d + j * kH, dj);
      const float* xj = x + j * kIn + cb;
      for (int c = 0; c < kQ; ++c) {
        const VF xs = Splat(xj[c]);
        for (int q = 0; q < kHP; ++q) a[c][q] = Fma(dj[q], xs, a[c][q]);
      }
    }
    for (int c = 0; c < kQ; ++c) Store16(dw + (cb + c) * kH, a[c]);
  }
  VF s0[kHP], s1[kHP];
  for (int q = 0; q < kHP; ++q) s0[q] = s1[q] = Zero();
  int j = 0;
  for (; j + 2 <= n; j += 2) {
    for (int q = 0; q < kHP; ++q) {
      s0[q] += Load(d + j * kH + q * kLanes);
      s1[q] += Load(d + (j + 1) * kH + q * kLanes);
    }
  }
  if (j < n) {
    for (int q = 0; q < kHP; ++q) s0[q] += Load(d + j * kH + q * kLanes);
  }
  for (int q = 0; q < kHP; ++q) Store(db + q * kLanes, Load(db + q * kLanes) + (s0[q] + s1[q]));
}

// Samples × native output vectors per register block of Layer1InputGrad (8 accumulators; two
// samples share each weight load).
constexpr int kInputGradSamples = 2;
constexpr int kInputGradParts = kF / kLanes;
constexpr int kInputGradChunk =
    kInputGradParts < 8 / kInputGradSamples ? kInputGradParts : 8 / kInputGradSamples;
static_assert(kInputGradParts % kInputGradChunk == 0);

// d_f_j = W1ᵀ·d_h1_j for the kS samples from j (w1t: W1ᵀ, column-major 64 × 16).
template <int kS>
NGF_KERNEL_INLINE void InputGradBlock(const float* w1t, const float* d_h1, float* d_f, int j) {
  constexpr int kChunk = kInputGradChunk;
  for (int q0 = 0; q0 < kInputGradParts; q0 += kChunk) {
    VF a[kS][kChunk];
    for (int s = 0; s < kS; ++s) {
      for (int q = 0; q < kChunk; ++q) a[s][q] = Zero();
    }
    for (int r = 0; r < kH; ++r) {
      VF ds[kS];
      for (int s = 0; s < kS; ++s) ds[s] = Splat(d_h1[(j + s) * kH + r]);
      for (int q = 0; q < kChunk; ++q) {
        const VF wq = Load(w1t + r * kF + (q0 + q) * kLanes);
        for (int s = 0; s < kS; ++s) a[s][q] = Fma(wq, ds[s], a[s][q]);
      }
    }
    for (int s = 0; s < kS; ++s) {
      for (int q = 0; q < kChunk; ++q) Store(d_f + (j + s) * kF + (q0 + q) * kLanes, a[s][q]);
    }
  }
}

// d_f = W1ᵀ·d_h1 per sample (64 outputs).
void Layer1InputGrad(const float* w1, const float* d_h1, float* d_f, int n) {
  alignas(64) float w1t[kF * kH];  // W1ᵀ column-major: column r (64 floats) = row r of W1
  for (int c = 0; c < kF; ++c) {
    for (int r = 0; r < kH; ++r) w1t[r * kF + c] = w1[c * kH + r];
  }
  int j = 0;
  for (; j + kInputGradSamples <= n; j += kInputGradSamples) {
    InputGradBlock<kInputGradSamples>(w1t, d_h1, d_f, j);
  }
  for (; j < n; ++j) InputGradBlock<1>(w1t, d_h1, d_f, j);
}

template <int K>
void DecoderBackwardK(const float* w, float* dw, int n, const float* f, const float* h1,
                      const float* h2, const float* d_o, float* d_h2, float* d_h1, float* d_f) {
  const float* w3 = w + MlpLayout::kW3Offset;
  float* dw3 = dw + MlpLayout::kW3Offset;
  float* db3 = dw + MlpLayout::B3Offset(K);
  // Layer 3: dW3 rows, db3 and d_h2 (masked by the ReLU) as K vector updates per sample.
  VF w3r[K][kHP], dw3r[K][kHP];
  W3Rows<K>(w3, w3r);
  W3Rows<K>(dw3, dw3r);
  float db3r[K] = {};
  for (int j = 0; j < n; ++j) {
    VF hj[kHP], dh[kHP];
    Load16(h2 + j * kH, hj);
    for (int q = 0; q < kHP; ++q) dh[q] = Zero();
    for (int r = 0; r < K; ++r) {
      const float g = d_o[j * K + r];
      const VF gs = Splat(g);
      for (int q = 0; q < kHP; ++q) {
        dw3r[r][q] = Fma(hj[q], gs, dw3r[r][q]);
        dh[q] = Fma(w3r[r][q], gs, dh[q]);
      }
      db3r[r] += g;
    }
    for (int q = 0; q < kHP; ++q) dh[q] = KeepIf(hj[q] > 0.0f, dh[q]);
    Store16(d_h2 + j * kH, dh);
  }
  for (int r = 0; r < K; ++r) {
    float row[kH];
    Store16(row, dw3r[r]);
    for (int c = 0; c < kH; ++c) dw3[c * K + r] = row[c];
    db3[r] += db3r[r];
  }
  // Layer 2: dW2, db2, then d_h1 = W2ᵀ·d_h2 masked by h1's ReLU.
  WeightGrad<kH>(d_h2, h1, dw + MlpLayout::kW2Offset, dw + MlpLayout::kB2Offset, n);
  alignas(64) float w2t[kH * kH];
  const float* w2 = w + MlpLayout::kW2Offset;
  for (int c = 0; c < kH; ++c) {
    for (int r = 0; r < kH; ++r) w2t[r * kH + c] = w2[c * kH + r];
  }
  DenseLayer<kH, true>(w2t, nullptr, d_h2, h1, d_h1, n);
  // Layer 1.
  WeightGrad<kF>(d_h1, f, dw + MlpLayout::kW1Offset, dw + MlpLayout::kB1Offset, n);
  Layer1InputGrad(w + MlpLayout::kW1Offset, d_h1, d_f, n);
}

void DecoderBackward(const float* params, float* dparams, int out_dim, int n, const float* f,
                     const float* h1, const float* h2, const float* d_out, float* d_h2, float* d_h1,
                     float* d_f) {
  if (out_dim == 1) {
    DecoderBackwardK<1>(params, dparams, n, f, h1, h2, d_out, d_h2, d_h1, d_f);
  } else {
    DecoderBackwardK<3>(params, dparams, n, f, h1, h2, d_out, d_h2, d_h1, d_f);
  }
}

// acc[0..kC) ← (keep ? acc : 0) + w·d, branch-free (a stale texel's first touch in an epoch
// reads zeros instead of its old values; LoadIf does not wait for its cold line then).
NGF_KERNEL_INLINE void AccumulateTexel(float* __restrict acc, bool keep, float w,
                                       const float* __restrict d) {
  const VF ws = Splat(w);
  for (int q = 0; q < kCP; ++q) {
    const VF a = LoadIf(keep, acc + q * kLanes);
    Store(acc + q * kLanes, Fma(ws, Load(d + q * kLanes), a));
  }
}

void Scatter(const int* width, int n, const TileCorners& tile, const float* d_features, float* grad,
             TouchList* touch) {
  int stride[kPlanesPerSet];
  for (int p = 0; p < kPlanesPerSet; ++p) stride[p] = width[p] * kC;
  // The bookkeeping in locals (so the accumulator stores cannot alias it); the list has a spare
  // slot for the unconditional write.
  uint8_t* __restrict stamp = touch->stamp;
  uint32_t* __restrict list = touch->list;
  uint32_t count = touch->count;
  const uint8_t epoch = touch->epoch;
  auto mark = [&](uint32_t t) {
    const bool was = stamp[t] == epoch;
    stamp[t] = epoch;
    list[count] = t;
    count += !was;
    return was;
  };
  for (int j = 0; j < n; ++j) {
    if (j + kPrefetchAhead < n) {
      for (int p = kPlanesPerLevel; p < kPlanesPerSet; ++p) {
        PrefetchCorners<1>(grad + static_cast<size_t>(tile.base[p][j + kPrefetchAhead]) * kC,
                           stride[p]);
      }
    }
    for (int level = 0; level < kLevels; ++level) {
      const float* d = d_features + j * kF + level * kC;
      for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
        const int p = level * kPlanesPerLevel + axes;
        const uint32_t t00 = tile.base[p][j], t01 = t00 + static_cast<uint32_t>(width[p]);
        float* g00 = grad + static_cast<size_t>(t00) * kC;
        float* g01 = g00 + stride[p];
        AccumulateTexel(g00, mark(t00), tile.w[0][p][j], d);
        AccumulateTexel(g00 + kC, mark(t00 + 1), tile.w[1][p][j], d);
        AccumulateTexel(g01, mark(t01), tile.w[2][p][j], d);
        AccumulateTexel(g01 + kC, mark(t01 + 1), tile.w[3][p][j], d);
      }
    }
  }
  touch->count = count;
}

}  // namespace

extern const TileKernels kTileKernels;
const TileKernels kTileKernels = {
    NGF_ISA_NAME,   ComputeCorners, Gather,          DecoderForward,
    ActivateKernel, ActivationGrad, DecoderBackward, Scatter,
};

}  // namespace ngf::field::internal::NGF_ISA_NS
