// Finite-difference checks of the double-precision ReferenceField: plane texels (inside and
// outside the box), decoder weights and biases of every layer, each head's activation, and the
// literal border clamping. Central differences in double with h = 1e-6: truncation error
// O(h²) ≈ 1e-12 and rounding ≈ 1e-16/h = 1e-10, so |fd − analytic| ≤ 1e-6·(|analytic| + 1e-3)
// is a tolerance with a wide margin that still catches any wrong term (which is O(1) off).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "field_test_util.h"
#include "ngf/reference/gradient_checker.h"
#include "ngf/reference/reference_field.h"

namespace ngf::field {
namespace {

using reference::ReferenceField;

struct Sample {
  Vec3d p;
  ReferenceField::OutputGrad g;
};

std::vector<Sample> MakeSamples(Rng& rng, const Bounds3f& box, int n, double outside) {
  std::vector<Sample> s;
  for (const Vec3f& p : testing::RandomPoints(rng, n, box, outside)) {
    Sample x;
    x.p = p.cast<double>();
    x.g.sdf = rng.Uniform(-1, 1);
    for (double& c : x.g.rgb) c = rng.Uniform(-1, 1);
    x.g.grasp = rng.Uniform(-1, 1);
    s.push_back(x);
  }
  return s;
}

// L = Σ_samples ⟨g, outputs⟩ over the heads in `heads`.
double Loss(const ReferenceField& ref, const std::vector<Sample>& samples, HeadMask heads) {
  double l = 0;
  for (const Sample& s : samples) {
    const ReferenceField::Output o = ref.Forward(s.p, heads);
    if (heads & kGeometry) l += s.g.sdf * o.sdf;
    if (heads & kColor) {
      for (int i = 0; i < 3; ++i) l += s.g.rgb[i] * o.rgb[i];
    }
    if (heads & kGraspness) l += s.g.grasp * o.grasp;
  }
  return l;
}

ReferenceField::Gradients Analytic(const ReferenceField& ref, const std::vector<Sample>& samples,
                                   HeadMask heads) {
  ReferenceField::Gradients g(ref);
  for (const Sample& s : samples) ref.Backward(s.p, heads, s.g, &g);
  return g;
}

// Central differences in double, h = 1e-6 (see the file comment for the tolerance).
::testing::AssertionResult CheckParam(ReferenceField& ref, std::vector<double>& params, size_t i,
                                      double analytic, const std::vector<Sample>& samples,
                                      HeadMask heads) {
  reference::GradientChecker check([&] { return Loss(ref, samples, heads); },
                                   {.step = 1e-6, .abs_tol = 1e-9, .rel_tol = 1e-6});
  check.Check(&params[i], analytic, absl::StrCat("param ", i));
  if (check.status().ok()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << check.status().message();
}

class ReferenceGradientTest : public ::testing::TestWithParam<int> {};

// Larger plane values than the default init so that the ReLUs see varied inputs.
TEST_P(ReferenceGradientTest, PlaneTexelsMatchFiniteDifferences) {
  const int branch = GetParam();
  const HeadMask head = 1u << branch;
  const NeuralGraspnessField field = testing::MakeField(testing::SmallConfig(0.5f));
  ReferenceField ref(field);
  Rng rng(11 + branch);
  const std::vector<Sample> samples = MakeSamples(rng, field.bounds_W(), 12, 0.3);
  const ReferenceField::Gradients g = Analytic(ref, samples, head);
  std::vector<size_t> nonzero;
  for (size_t i = 0; i < g.planes[branch].size(); ++i) {
    if (g.planes[branch][i] != 0) nonzero.push_back(i);
  }
  ASSERT_GT(nonzero.size(), 1000u);
  // Every 7th non-zero entry (a few hundred), plus a few untouched ones that must be 0.
  int checked = 0;
  for (size_t k = 0; k < nonzero.size(); k += 7, ++checked) {
    ASSERT_TRUE(CheckParam(ref, ref.plane(branch), nonzero[k], g.planes[branch][nonzero[k]],
                           samples, head));
  }
  EXPECT_GT(checked, 100);
  for (size_t i = 0; i < g.planes[branch].size(); i += 997) {
    if (g.planes[branch][i] == 0) {
      ASSERT_TRUE(CheckParam(ref, ref.plane(branch), i, 0.0, samples, head));
    }
  }
  // Other branches get nothing.
  for (int b = 0; b < kNumBranches; ++b) {
    if (b == branch) continue;
    for (double v : g.planes[b]) ASSERT_EQ(v, 0.0);
    for (double v : g.decoders[b]) ASSERT_EQ(v, 0.0);
  }
}

TEST_P(ReferenceGradientTest, DecoderWeightsAndBiasesMatchFiniteDifferences) {
  const int branch = GetParam();
  const HeadMask head = 1u << branch;
  const NeuralGraspnessField field = testing::MakeField(testing::SmallConfig(0.5f));
  ReferenceField ref(field);
  Rng rng(21 + branch);
  const std::vector<Sample> samples = MakeSamples(rng, field.bounds_W(), 10, 0.2);
  const ReferenceField::Gradients g = Analytic(ref, samples, head);
  const std::vector<double>& d = g.decoders[branch];
  // Every parameter: W1, b1, W2, b2, W3, b3.
  int nonzero = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    nonzero += d[i] != 0;
    ASSERT_TRUE(CheckParam(ref, ref.decoder(branch), i, d[i], samples, head));
  }
  EXPECT_GT(nonzero, static_cast<int>(d.size()) / 3);
  const int b3 = Mlp::kW3Offset + HeadDim(branch) * Mlp::kHidden;
  for (int i = b3; i < static_cast<int>(d.size()); ++i) EXPECT_NE(d[i], 0.0);
}

INSTANTIATE_TEST_SUITE_P(Branches, ReferenceGradientTest,
                         ::testing::Values(kGeometryBranch, kAppearanceBranch, kGraspnessBranch),
                         [](const auto& info) { return std::string(BranchName(info.param)); });

// Each head's activation: the output is tanh / sigmoid / identity of the last layer, checked
// with large last-layer biases that drive tanh and sigmoid well into their curved range.
TEST(ReferenceActivationTest, HeadsApplyTheirActivation) {
  NeuralGraspnessField field = testing::MakeField(testing::SmallConfig(0.01f));
  ReferenceField ref(field);
  const Vec3d p(0.05, 0.02, 0.05);
  for (int b = 0; b < kNumBranches; ++b) {
    const int b3 = Mlp::kW3Offset + HeadDim(b) * Mlp::kHidden;
    for (double bias : {-3.0, -0.5, 0.0, 0.7, 2.5}) {
      ReferenceField r2 = ref;
      // Zero W3 so that the pre-activation equals the bias.
      for (int i = Mlp::kW3Offset; i < b3; ++i) r2.decoder(b)[i] = 0;
      for (int k = 0; k < HeadDim(b); ++k) r2.decoder(b)[b3 + k] = bias + k;
      const ReferenceField::Output o = r2.Forward(p, 1u << b);
      if (b == kGeometryBranch) {
        EXPECT_NEAR(o.sdf, std::tanh(bias), 1e-15);
      } else if (b == kAppearanceBranch) {
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(o.rgb[k], 1 / (1 + std::exp(-(bias + k))), 1e-15);
      } else {
        EXPECT_NEAR(o.grasp, bias, 1e-15);
      }
      // And the gradient through the activation, w.r.t. the bias.
      Rng rng(3);
      std::vector<Sample> samples = MakeSamples(rng, field.bounds_W(), 3, 0.0);
      const ReferenceField::Gradients g = Analytic(r2, samples, 1u << b);
      for (int k = 0; k < HeadDim(b); ++k) {
        ASSERT_TRUE(CheckParam(r2, r2.decoder(b), b3 + k, g.decoders[b][b3 + k], samples, 1u << b));
      }
    }
  }
}

// Points outside the box read the features of the clamped point, and send gradients only to
// border texels of the clamped axis.
TEST(ReferenceClampTest, OutsidePointsUseBorderTexels) {
  const NeuralGraspnessField field = testing::MakeField(testing::SmallConfig(0.5f));
  ReferenceField ref(field);
  const Bounds3f& box = field.bounds_W();
  const Vec3d inside(0.013, -0.071, 0.042);
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      Vec3d out = inside, clamped = inside;
      out[axis] = side ? box.max[axis] + 0.2 : box.min[axis] - 0.37;
      clamped[axis] = side ? box.max[axis] : box.min[axis];
      for (int b = 0; b < kNumBranches; ++b) {
        const auto fo = ref.Features(b, out), fc = ref.Features(b, clamped);
        for (int i = 0; i < kFeatureDim; ++i) ASSERT_NEAR(fo[i], fc[i], 1e-12);
      }
      // Gradient of a geometry output at the outside point, and FD on those texels.
      std::vector<Sample> samples(1);
      samples[0].p = out;
      samples[0].g.sdf = 1.0;
      const ReferenceField::Gradients g = Analytic(ref, samples, kGeometry);
      const FeaturePlanes& planes = field.planes(kGeometryBranch);
      int touched = 0;
      for (int pl = 0; pl < kPlanesPerSet; ++pl) {
        const int axes = pl % kPlanesPerLevel;
        const PlaneShape s = planes.shape(pl);
        for (int row = 0; row < s.height; ++row) {
          for (int col = 0; col < s.width; ++col) {
            const size_t t = planes.plane_offset(pl) + row * s.width + col;
            bool any = false;
            for (int c = 0; c < kChannels; ++c) any |= g.planes[0][t * kChannels + c] != 0;
            if (!any) continue;
            ++touched;
            // A plane spanning the clamped axis may only have gradients on that border.
            if (PlaneAxisU(axes) == axis) {
              ASSERT_EQ(col, side ? s.width - 1 : 0);
            }
            if (PlaneAxisV(axes) == axis) {
              ASSERT_EQ(row, side ? s.height - 1 : 0);
            }
            ASSERT_TRUE(CheckParam(ref, ref.plane(0), t * kChannels + 5,
                                   g.planes[0][t * kChannels + 5], samples, kGeometry));
          }
        }
      }
      EXPECT_GT(touched, 6);
    }
  }
}

}  // namespace
}  // namespace ngf::field
