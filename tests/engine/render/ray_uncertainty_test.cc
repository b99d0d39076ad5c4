#include "ngf/render/ray_uncertainty.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace ngf::render {
namespace {

TEST(WeightEntropyTest, PeakedIsZeroSpreadIsLogN) {
  EXPECT_NEAR(WeightEntropy(std::vector<float>{0, 1, 0, 0}), 0.0, 1e-6);
  EXPECT_NEAR(WeightEntropy(std::vector<float>{0.25f, 0.25f, 0.25f, 0.25f}), std::log(4.0), 1e-6);
  // Normalised: the scale of the weights does not matter.
  EXPECT_NEAR(WeightEntropy(std::vector<float>{0.1f, 0.1f}), std::log(2.0), 1e-6);
  EXPECT_EQ(WeightEntropy(std::vector<float>{0, 0}), 0.0);
  EXPECT_EQ(WeightEntropy({}), 0.0);
}

TEST(VarianceReductionTest, MatchesTheGaussianUpdate) {
  // One sample with all the weight: ray variance β², posterior β²/2.
  EXPECT_NEAR(VarianceReduction(std::vector<float>{1}, std::vector<float>{0.8f}), 0.4, 1e-6);
  // Two samples: β²(r) = Σ w²β²; gain Σ β² − (1/β² + w²/β²(r))⁻¹.
  const std::vector<float> w = {0.6f, 0.3f}, b = {1.0f, 0.5f};
  const double r = 0.36 * 1.0 + 0.09 * 0.5;
  const double expected =
      (1.0 - 1.0 / (1.0 / 1.0 + 0.36 / r)) + (0.5 - 1.0 / (1.0 / 0.5 + 0.09 / r));
  EXPECT_NEAR(VarianceReduction(w, b), expected, 1e-6);
  // More prior uncertainty, more to gain.
  EXPECT_GT(VarianceReduction(w, std::vector<float>{2.0f, 1.0f}), VarianceReduction(w, b));
  EXPECT_EQ(VarianceReduction(std::vector<float>{0, 0}, b), 0.0);
}

}  // namespace
}  // namespace ngf::render
