// Tile kernels shared by the field's training path (field.cc) and its folded
// inference path (folded_branch.cc), internal to the field module: the
// bilinear corner computation of the plane sampling contract (feature_planes.h)
// and the register-blocked dense layer of the decoders.
#ifndef NGF_SRC_FIELD_TILE_KERNELS_H_
#define NGF_SRC_FIELD_TILE_KERNELS_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "ngf/field/feature_planes.h"
#include "ngf/field/field.h"
#include "ngf/field/mlp.h"

namespace ngf::field::internal {

// Per plane and sample of a tile: set-wide texel index of the (col0, row0) corner and the
// bilinear weights of the corners (col0, row0), (col0 + 1, row0), (col0, row0 + 1),
// (col0 + 1, row0 + 1): (1 − fu)(1 − fv), fu(1 − fv), (1 − fu)fv, fu·fv with fu, fv the
// fractions along the plane's width and height.
struct TileCorners {
  alignas(64) uint32_t base[kPlanesPerSet][kMaxTile];
  alignas(64) float w[4][kPlanesPerSet][kMaxTile];
};

// Per-plane constants of the texel-coordinate map x = (p − min)·(N − 1)/(max − min), computed
// in double so the bilinear fractions are accurate to float rounding even on 210-texel planes.
struct PlaneMap {
  int axis_u, axis_v;
  double lo_u, lo_v, scale_u, scale_v, max_u, max_v;
  int width;
  uint32_t offset;
};

inline std::array<PlaneMap, kPlanesPerSet> PlaneMaps(
    const Bounds3f& b, const std::array<PlaneShape, kPlanesPerSet>& shapes,
    const std::array<uint32_t, kPlanesPerSet>& offsets) {
  std::array<PlaneMap, kPlanesPerSet> maps;
  for (int p = 0; p < kPlanesPerSet; ++p) {
    const int axes = p % kPlanesPerLevel;
    const PlaneShape s = shapes[p];
    PlaneMap& m = maps[p];
    m.axis_u = PlaneAxisU(axes);
    m.axis_v = PlaneAxisV(axes);
    m.lo_u = b.min[m.axis_u];
    m.lo_v = b.min[m.axis_v];
    m.scale_u = (s.width - 1) / (static_cast<double>(b.max[m.axis_u]) - b.min[m.axis_u]);
    m.scale_v = (s.height - 1) / (static_cast<double>(b.max[m.axis_v]) - b.min[m.axis_v]);
    m.max_u = s.width - 1;
    m.max_v = s.height - 1;
    m.width = s.width;
    m.offset = offsets[p];
  }
  return maps;
}

inline std::array<PlaneMap, kPlanesPerSet> PlaneMaps(const FeaturePlanes& planes) {
  std::array<PlaneShape, kPlanesPerSet> shapes;
  std::array<uint32_t, kPlanesPerSet> offsets;
  for (int p = 0; p < kPlanesPerSet; ++p) {
    shapes[p] = planes.shape(p);
    offsets[p] = planes.plane_offset(p);
  }
  return PlaneMaps(planes.bounds_W(), shapes, offsets);
}

// Per plane: clamps the continuous texel coordinates to [0, N − 1] (NaN reads 0) and splits
// them into the lower corner (at most N − 2, so the upper corner exists; at the far border the
// fraction is 1) and the fraction. Branch-free loops over contiguous arrays, so they vectorise.
inline void ComputeCorners(const std::array<PlaneMap, kPlanesPerSet>& maps,
                           const double (&coord)[3][kMaxTile], int n, TileCorners& c) {
  for (int p = 0; p < kPlanesPerSet; ++p) {
    const PlaneMap& m = maps[p];
    const double* __restrict pu = coord[m.axis_u];
    const double* __restrict pv = coord[m.axis_v];
    float* __restrict w00 = c.w[0][p];
    float* __restrict w10 = c.w[1][p];
    float* __restrict w01 = c.w[2][p];
    float* __restrict w11 = c.w[3][p];
    uint32_t* __restrict base = c.base[p];
    const int last_u = m.width - 2, last_v = static_cast<int>(m.max_v) - 1;
    for (int j = 0; j < n; ++j) {
      double u = (pu[j] - m.lo_u) * m.scale_u;
      double v = (pv[j] - m.lo_v) * m.scale_v;
      u = u > 0 ? u : 0;
      v = v > 0 ? v : 0;
      u = u < m.max_u ? u : m.max_u;
      v = v < m.max_v ? v : m.max_v;
      int iu = static_cast<int>(u), iv = static_cast<int>(v);
      iu = iu < last_u ? iu : last_u;
      iv = iv < last_v ? iv : last_v;
      const float fu = static_cast<float>(u - iu), fv = static_cast<float>(v - iv);
      w00[j] = (1 - fu) * (1 - fv);
      w10[j] = fu * (1 - fv);
      w01[j] = (1 - fu) * fv;
      w11[j] = fu * fv;
      base[j] = m.offset + static_cast<uint32_t>(iv * m.width + iu);
    }
  }
}

inline constexpr int kH = Mlp::kHidden;

// The decoder's products, register-blocked by hand for any tile width n (no packing; bias and
// ReLU fused). Activations are column-major: a layer input x is kIn × n, hidden activations and
// their gradients are kH × n; weights are column-major kH × kIn (column c at w + c·kH).
using V16 = Eigen::Matrix<float, kH, 1>;
using CV16 = Eigen::Map<const V16>;

// y = relu(W·x + b) (kMasked false) or y = (mask > 0 ? W·x : 0) (kMasked true, b ignored: the
// ReLU backward of the layer whose output is `mask`), W kH × kIn.
template <bool kMasked>
__attribute__((always_inline)) inline void StoreActivation(const V16& a, const float* mask,
                                                           float* y, int j) {
  Eigen::Map<V16> yj(y + j * kH);
  if constexpr (kMasked) {
    yj = (CV16(mask + j * kH).array() > 0.0f).select(a, V16::Zero());
  } else {
    yj = a.cwiseMax(0.0f);
  }
}

template <int kIn, bool kMasked>
inline void DenseLayer(const float* w, const float* b, const float* x, const float* mask, float* y,
                       int n) {
  constexpr int kB = 8;  // samples per block: 8 independent accumulators
  const V16 bias = kMasked ? V16::Zero() : V16(CV16(b));
  int j = 0;
  for (; j + kB <= n; j += kB) {
    V16 a[kB];
    for (int s = 0; s < kB; ++s) a[s] = bias;
    const float* xj = x + j * kIn;
    for (int c = 0; c < kIn; ++c) {
      const V16 wc = CV16(w + c * kH);
      for (int s = 0; s < kB; ++s) a[s] += wc * xj[s * kIn + c];
    }
    for (int s = 0; s < kB; ++s) {
      StoreActivation<kMasked>(a[s], mask, y, j + s);
    }
  }
  for (; j < n; ++j) {
    V16 a = bias;
    for (int c = 0; c < kIn; ++c) a += CV16(w + c * kH) * x[j * kIn + c];
    StoreActivation<kMasked>(a, mask, y, j);
  }
}

}  // namespace ngf::field::internal

#endif  // NGF_SRC_FIELD_TILE_KERNELS_H_
