#include "ngf/reference/reference_field.h"

#include <algorithm>
#include <cmath>

namespace ngf::reference {

using namespace ::ngf::field;  // NOLINT(build/namespaces)

ReferenceField::ReferenceField(const NeuralGraspnessField& field)
    : bounds_W_(field.bounds_W()), beta_(field.beta()) {
  for (int b = 0; b < kNumBranches; ++b) {
    const FeaturePlanes& planes = field.planes(b);
    for (int p = 0; p < kPlanesPerSet; ++p) {
      shapes_[b][p] = planes.shape(p);
      offsets_[b][p] = planes.plane_offset(p);
    }
    planes_[b].assign(planes.data().begin(), planes.data().end());
    decoders_[b].assign(field.decoder(b).params().begin(), field.decoder(b).params().end());
    out_dims_[b] = field.decoder(b).out_dim();
  }
}

ReferenceField::Gradients::Gradients(const ReferenceField& ref) {
  for (int b = 0; b < kNumBranches; ++b) {
    planes[b].assign(ref.planes_[b].size(), 0.0);
    decoders[b].assign(ref.decoders_[b].size(), 0.0);
  }
}

void ReferenceField::Gradients::Clear() {
  for (int b = 0; b < kNumBranches; ++b) {
    std::fill(planes[b].begin(), planes[b].end(), 0.0);
    std::fill(decoders[b].begin(), decoders[b].end(), 0.0);
  }
}

std::array<ReferenceField::Corner, 4> ReferenceField::Corners(int branch, int plane,
                                                              const Vec3d& p_W) const {
  const int axes = plane % kPlanesPerLevel;
  const int axis[2] = {PlaneAxisU(axes), PlaneAxisV(axes)};
  const PlaneShape shape = shapes_[branch][plane];
  const int size[2] = {shape.width, shape.height};
  int lo[2], hi[2];
  double frac[2];
  for (int k = 0; k < 2; ++k) {
    const double mn = bounds_W_.min[axis[k]], mx = bounds_W_.max[axis[k]];
    // normalize_3d_coordinate, then grid_sample's unnormalisation with align_corners=True and
    // padding_mode='border'.
    const double u = (p_W[axis[k]] - mn) / (mx - mn) * 2.0 - 1.0;
    double x = (u + 1.0) / 2.0 * (size[k] - 1);
    x = std::clamp(x, 0.0, static_cast<double>(size[k] - 1));
    lo[k] = static_cast<int>(std::floor(x));
    hi[k] = std::min(lo[k] + 1, size[k] - 1);
    frac[k] = x - lo[k];
  }
  auto texel = [&](int col, int row) {
    return static_cast<int>(offsets_[branch][plane]) + row * shape.width + col;
  };
  return {{{texel(lo[0], lo[1]), (1 - frac[0]) * (1 - frac[1])},
           {texel(hi[0], lo[1]), frac[0] * (1 - frac[1])},
           {texel(lo[0], hi[1]), (1 - frac[0]) * frac[1]},
           {texel(hi[0], hi[1]), frac[0] * frac[1]}}};
}

std::array<double, kFeatureDim> ReferenceField::Features(int branch, const Vec3d& p_W) const {
  std::array<double, kFeatureDim> f{};
  for (int level = 0; level < kLevels; ++level) {
    for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
      for (const Corner& c : Corners(branch, PlaneIndex(level, axes), p_W)) {
        for (int ch = 0; ch < kChannels; ++ch) {
          f[level * kChannels + ch] += c.weight * planes_[branch][c.texel * kChannels + ch];
        }
      }
    }
  }
  return f;
}

namespace {

constexpr int kIn = Mlp::kIn;
constexpr int kH = Mlp::kHidden;

// Column-major [rows × cols] weight at `offset` of a flat parameter vector.
inline double W(const std::vector<double>& p, int offset, int rows, int r, int c) {
  return p[offset + c * rows + r];
}

struct Activations {
  std::array<double, kIn> x;
  std::array<double, kH> h1, h2;  // post-ReLU
  std::array<double, 3> out;      // pre-activation
};

Activations MlpForward(const std::vector<double>& p, int k, const std::array<double, kIn>& x) {
  Activations a;
  a.x = x;
  for (int r = 0; r < kH; ++r) {
    double s = p[Mlp::kB1Offset + r];
    for (int c = 0; c < kIn; ++c) s += W(p, Mlp::kW1Offset, kH, r, c) * x[c];
    a.h1[r] = s > 0 ? s : 0;
  }
  for (int r = 0; r < kH; ++r) {
    double s = p[Mlp::kB2Offset + r];
    for (int c = 0; c < kH; ++c) s += W(p, Mlp::kW2Offset, kH, r, c) * a.h1[c];
    a.h2[r] = s > 0 ? s : 0;
  }
  const int b3 = Mlp::kW3Offset + k * kH;
  for (int r = 0; r < k; ++r) {
    double s = p[b3 + r];
    for (int c = 0; c < kH; ++c) s += W(p, Mlp::kW3Offset, k, r, c) * a.h2[c];
    a.out[r] = s;
  }
  return a;
}

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

ReferenceField::Output ReferenceField::Forward(const Vec3d& p_W, HeadMask heads) const {
  Output out;
  for (int b = 0; b < kNumBranches; ++b) {
    if (!(heads & (1u << b))) continue;
    const Activations a = MlpForward(decoders_[b], out_dims_[b], Features(b, p_W));
    if (b == kGeometryBranch) {
      out.sdf = std::tanh(a.out[0]);
    } else if (b == kAppearanceBranch) {
      for (int i = 0; i < 3; ++i) out.rgb[i] = Sigmoid(a.out[i]);
    } else {
      out.grasp = a.out[0];
    }
  }
  return out;
}

void ReferenceField::Backward(const Vec3d& p_W, HeadMask heads, const OutputGrad& dout,
                              Gradients* grads) const {
  for (int b = 0; b < kNumBranches; ++b) {
    if (!(heads & (1u << b))) continue;
    const std::vector<double>& p = decoders_[b];
    std::vector<double>& dp = grads->decoders[b];
    const int k = out_dims_[b];
    const Activations a = MlpForward(p, k, Features(b, p_W));

    // Output activation.
    std::array<double, 3> d_out{};
    if (b == kGeometryBranch) {
      const double s = std::tanh(a.out[0]);
      d_out[0] = dout.sdf * (1 - s * s);
    } else if (b == kAppearanceBranch) {
      for (int i = 0; i < 3; ++i) {
        const double c = Sigmoid(a.out[i]);
        d_out[i] = dout.rgb[i] * c * (1 - c);
      }
    } else {
      d_out[0] = dout.grasp;
    }

    // Layer 3.
    const int b3 = Mlp::kW3Offset + k * kH;
    std::array<double, kH> d_h2{};
    for (int r = 0; r < k; ++r) {
      dp[b3 + r] += d_out[r];
      for (int c = 0; c < kH; ++c) {
        dp[Mlp::kW3Offset + c * k + r] += d_out[r] * a.h2[c];
        d_h2[c] += W(p, Mlp::kW3Offset, k, r, c) * d_out[r];
      }
    }
    // Layer 2 (ReLU: gradient only where the output was positive).
    std::array<double, kH> d_h1{};
    for (int r = 0; r < kH; ++r) {
      if (!(a.h2[r] > 0)) continue;
      dp[Mlp::kB2Offset + r] += d_h2[r];
      for (int c = 0; c < kH; ++c) {
        dp[Mlp::kW2Offset + c * kH + r] += d_h2[r] * a.h1[c];
        d_h1[c] += W(p, Mlp::kW2Offset, kH, r, c) * d_h2[r];
      }
    }
    // Layer 1.
    std::array<double, kIn> d_x{};
    for (int r = 0; r < kH; ++r) {
      if (!(a.h1[r] > 0)) continue;
      dp[Mlp::kB1Offset + r] += d_h1[r];
      for (int c = 0; c < kIn; ++c) {
        dp[Mlp::kW1Offset + c * kH + r] += d_h1[r] * a.x[c];
        d_x[c] += W(p, Mlp::kW1Offset, kH, r, c) * d_h1[r];
      }
    }
    // Planes: every plane of a level receives that level's feature gradient, weighted.
    for (int level = 0; level < kLevels; ++level) {
      for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
        for (const Corner& c : Corners(b, PlaneIndex(level, axes), p_W)) {
          for (int ch = 0; ch < kChannels; ++ch) {
            grads->planes[b][c.texel * kChannels + ch] += c.weight * d_x[level * kChannels + ch];
          }
        }
      }
    }
  }
}

}  // namespace ngf::reference
