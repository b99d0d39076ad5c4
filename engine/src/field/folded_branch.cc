#include "ngf/field/folded_branch.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <cassert>

#include "tile_kernels.h"

namespace ngf::field {
namespace {

using internal::CV16;
using internal::kH;
using internal::V16;

// Folded values per texel: one hidden layer's width.
constexpr int kFolded = kH;
// Prefetch distance (samples) of the folded gathers.
constexpr int kPrefetchAhead = 4;

}  // namespace

FoldedBranch FoldedBranch::Fold(const NeuralGraspnessField& field, int branch) {
  FoldedBranch f;
  f.Update(field, branch);
  return f;
}

void FoldedBranch::Update(const NeuralGraspnessField& field, int branch) {
  assert(branch >= 0 && branch < kNumBranches);
  const FeaturePlanes& planes = field.planes(branch);
  FoldedBranch& f = *this;
  f.branch_ = branch;
  f.bounds_W_ = planes.bounds_W();
  for (int p = 0; p < kPlanesPerSet; ++p) {
    f.shapes_[p] = planes.shape(p);
    f.offsets_[p] = planes.plane_offset(p);
  }
  f.decoder_ = field.decoder(branch);
  const uint32_t texels = planes.num_texels();
  if (f.folded_.size() != static_cast<size_t>(texels) * kFolded) {
    decltype(f.folded_)().swap(f.folded_);  // release first: old and new never coexist
    f.folded_.resize(static_cast<size_t>(texels) * kFolded);
  }
  const float* w1 = f.decoder_.params().data() + Mlp::kW1Offset;
  // Two levels in plane order: texels from the first fine plane on are fine.
  static_assert(kLevels == 2);
  const uint32_t fine_start = planes.plane_offset(PlaneIndex(1, 0));
  float* dst = f.folded_.data();
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, texels, 2048), [&](const auto& r) {
    for (uint32_t t = r.begin(); t != r.end(); ++t) {
      // Column c of W1 (16 floats at w1 + 16c) reads feature c; level L's channels are
      // features L·kChannels … L·kChannels + kChannels − 1.
      const float* w = w1 + (t >= fine_start ? kChannels : 0) * kH;
      const float* x = planes.texel(t);
      V16 a0 = V16::Zero(), a1 = V16::Zero();
      for (int c = 0; c < kChannels; c += 2) {
        a0 += CV16(w + c * kH) * x[c];
        a1 += CV16(w + (c + 1) * kH) * x[c + 1];
      }
      Eigen::Map<V16>(dst + static_cast<size_t>(t) * kFolded) = a0 + a1;
    }
  });
}

void FoldedBranch::Evaluate(absl::Span<const Vec3f> points_W, absl::Span<float> out) const {
  assert(!empty());
  const int k = out_dim();
  const size_t total = points_W.size();
  assert(out.size() >= static_cast<size_t>(k) * total);
  const std::array<internal::PlaneMap, kPlanesPerSet> maps =
      internal::PlaneMaps(bounds_W_, shapes_, offsets_);
  int stride[kPlanesPerSet];
  for (int p = 0; p < kPlanesPerSet; ++p) stride[p] = shapes_[p].width * kFolded;
  const float* data = folded_.data();
  const float* w = decoder_.params().data();
  const V16 b1 = CV16(w + Mlp::kB1Offset);
  const float* w3 = w + Mlp::kW3Offset;  // k × 16, column-major
  const float* b3 = w + decoder_.b3_offset();
  V16 w3r[Mlp::kMaxOut];
  for (int r = 0; r < k; ++r) {
    for (int c = 0; c < kH; ++c) w3r[r][c] = w3[c * k + r];
  }

  alignas(64) double coord[3][kMaxTile];
  alignas(64) internal::TileCorners corners;
  alignas(64) float h1[kH * kMaxTile];
  alignas(64) float h2[kH * kMaxTile];
  for (size_t lo = 0; lo < total; lo += kMaxTile) {
    const int n = static_cast<int>(std::min<size_t>(kMaxTile, total - lo));
    for (int j = 0; j < n; ++j) {
      for (int a = 0; a < 3; ++a) coord[a][j] = points_W[lo + j][a];
    }
    internal::ComputeCorners(maps, coord, n, corners);
    for (int j = 0; j < n; ++j) {
      if (j + kPrefetchAhead < n) {
        // The fine level; the coarse planes stay cached. A folded texel is one 64-byte line.
        for (int p = PlaneIndex(1, 0); p < kPlanesPerSet; ++p) {
          const float* t00 =
              data + static_cast<size_t>(corners.base[p][j + kPrefetchAhead]) * kFolded;
          __builtin_prefetch(t00, 0, 3);
          __builtin_prefetch(t00 + kFolded, 0, 3);
          __builtin_prefetch(t00 + stride[p], 0, 3);
          __builtin_prefetch(t00 + stride[p] + kFolded, 0, 3);
        }
      }
      // Two chains (the corner rows) over the six planes.
      V16 a0 = b1, a1 = V16::Zero();
      for (int p = 0; p < kPlanesPerSet; ++p) {
        const float* t00 = data + static_cast<size_t>(corners.base[p][j]) * kFolded;
        const float* t01 = t00 + stride[p];
        a0 += corners.w[0][p][j] * CV16(t00) + corners.w[1][p][j] * CV16(t00 + kFolded);
        a1 += corners.w[2][p][j] * CV16(t01) + corners.w[3][p][j] * CV16(t01 + kFolded);
      }
      Eigen::Map<V16>(h1 + j * kH) = (a0 + a1).cwiseMax(0.0f);
    }
    internal::DenseLayer<kH, false>(w + Mlp::kW2Offset, w + Mlp::kB2Offset, h1, nullptr, h2, n);
    float* y = out.data() + lo * k;
    for (int j = 0; j < n; ++j) {
      const V16 hj = CV16(h2 + j * kH);
      for (int r = 0; r < k; ++r) y[j * k + r] = b3[r] + w3r[r].dot(hj);
    }
    Eigen::Map<Eigen::ArrayXf> a(y, static_cast<Eigen::Index>(k) * n);
    switch (branch_) {
      case kGeometryBranch:
        a = a.tanh();  // as Forward
        break;
      case kAppearanceBranch:
        a = a.logistic();
        break;
      default:
        break;
    }
  }
}

}  // namespace ngf::field
