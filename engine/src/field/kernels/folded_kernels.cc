// The folded branch's kernels for one ISA (compiled once per kernel ISA, see field_kernels.h):
// folding the decoder's first layer into the texels, and evaluating a head from the folded
// texels (folded_branch.h).
#include "core/kernel_simd.h"
#include "field/kernels/decoder_math.h"
#include "field/kernels/field_kernels.h"

namespace ngf::field::internal::NGF_ISA_NS {

extern const TileKernels kTileKernels;  // this ISA's (tile_kernels.cc): the corners

namespace {

// Folded values per texel: one hidden layer's width (one 64-byte line).
constexpr int kFolded = kH;
// Prefetch distance (samples) of the folded gathers.
constexpr int kPrefetchAhead = 4;

void Fold(const float* w1, uint32_t fine_start, const float* planes, uint32_t begin, uint32_t end,
          float* folded) {
  for (uint32_t t = begin; t < end; ++t) {
    // Column c of W1 (16 floats at w1 + 16c) reads feature c; level L's channels are features
    // L·kChannels … L·kChannels + kChannels − 1.
    const float* w = w1 + (t >= fine_start ? kChannels : 0) * kH;
    const float* x = planes + size_t{t} * kChannels;
    VF a0[kHP], a1[kHP];
    for (int q = 0; q < kHP; ++q) a0[q] = a1[q] = Zero();
    for (int c = 0; c < kChannels; c += 2) {
      const VF x0 = Splat(x[c]), x1 = Splat(x[c + 1]);
      for (int q = 0; q < kHP; ++q) {
        a0[q] = Fma(Load(w + c * kH + q * kLanes), x0, a0[q]);
        a1[q] = Fma(Load(w + (c + 1) * kH + q * kLanes), x1, a1[q]);
      }
    }
    for (int q = 0; q < kHP; ++q) Store(folded + size_t{t} * kFolded + q * kLanes, a0[q] + a1[q]);
  }
}

// One tile: h1 = relu(b1 + Σ_planes bilinear(folded)), then layers 2 and 3 into y (k × n).
template <int K>
void EvaluateTile(const FoldedView& view, const TileCorners& corners, int n, float* y) {
  const float* data = view.folded;
  const float* w = view.decoder;
  int stride[kPlanesPerSet];
  for (int p = 0; p < kPlanesPerSet; ++p) stride[p] = view.maps[p].width * kFolded;
  VF b1[kHP];
  Load16(w + MlpLayout::kB1Offset, b1);
  alignas(64) float h1[kH * kMaxTile];
  alignas(64) float h2[kH * kMaxTile];
  for (int j = 0; j < n; ++j) {
    if (j + kPrefetchAhead < n) {
      // The fine level; the coarse planes stay cached. A folded texel is one 64-byte line.
      for (int p = kPlanesPerLevel; p < kPlanesPerSet; ++p) {
        const float* t00 =
            data + static_cast<size_t>(corners.base[p][j + kPrefetchAhead]) * kFolded;
        __builtin_prefetch(t00, 0, 3);
        __builtin_prefetch(t00 + kFolded, 0, 3);
        __builtin_prefetch(t00 + stride[p], 0, 3);
        __builtin_prefetch(t00 + stride[p] + kFolded, 0, 3);
      }
    }
    // Two chains (the corner rows) over the six planes.
    VF a0[kHP], a1[kHP];
    for (int q = 0; q < kHP; ++q) {
      a0[q] = b1[q];
      a1[q] = Zero();
    }
    for (int p = 0; p < kPlanesPerSet; ++p) {
      const float* t00 = data + static_cast<size_t>(corners.base[p][j]) * kFolded;
      const float* t01 = t00 + stride[p];
      const VF w00 = Splat(corners.w[0][p][j]), w10 = Splat(corners.w[1][p][j]);
      const VF w01 = Splat(corners.w[2][p][j]), w11 = Splat(corners.w[3][p][j]);
      for (int q = 0; q < kHP; ++q) {
        const int o = q * kLanes;
        a0[q] = Fma(w00, Load(t00 + o), a0[q]);
        a0[q] = Fma(w10, Load(t00 + kFolded + o), a0[q]);
        a1[q] = Fma(w01, Load(t01 + o), a1[q]);
        a1[q] = Fma(w11, Load(t01 + kFolded + o), a1[q]);
      }
    }
    VF h[kHP];
    for (int q = 0; q < kHP; ++q) h[q] = Relu(a0[q] + a1[q]);
    Store16(h1 + j * kH, h);
  }
  DenseLayer<kH, false>(w + MlpLayout::kW2Offset, w + MlpLayout::kB2Offset, h1, nullptr, h2, n);
  OutputLayer<K>(w + MlpLayout::kW3Offset, w + MlpLayout::B3Offset(K), h2, y, n);
  Activate(view.activation, y, K * n);
}

void Evaluate(const FoldedView& view, const float* xyz, size_t total, float* out) {
  alignas(64) double coord[3][kMaxTile];
  alignas(64) TileCorners corners;
  const int k = view.out_dim;
  for (size_t lo = 0; lo < total; lo += kMaxTile) {
    const int n = static_cast<int>(total - lo < kMaxTile ? total - lo : kMaxTile);
    for (int j = 0; j < n; ++j) {
      for (int a = 0; a < 3; ++a) coord[a][j] = xyz[3 * (lo + j) + a];
    }
    kTileKernels.compute_corners(view.maps, coord, n, &corners);
    if (k == 1) {
      EvaluateTile<1>(view, corners, n, out + lo);
    } else {
      EvaluateTile<3>(view, corners, n, out + 3 * lo);
    }
  }
}

}  // namespace

extern const FoldedKernels kFoldedKernels;
const FoldedKernels kFoldedKernels = {NGF_ISA_NAME, Fold, Evaluate};

}  // namespace ngf::field::internal::NGF_ISA_NS
