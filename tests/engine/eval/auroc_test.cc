#include "ngf/eval/auroc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ngf/core/random.h"

namespace ngf::eval {
namespace {

// The definition: over all (positive, negative) pairs, 1 when the positive scores higher, 1/2 on
// a tie.
double PairCount(const std::vector<float>& s, const std::vector<uint8_t>& y) {
  double wins = 0, pairs = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (!y[i]) continue;
    for (size_t j = 0; j < s.size(); ++j) {
      if (y[j]) continue;
      pairs += 1;
      wins += s[i] > s[j] ? 1.0 : s[i] == s[j] ? 0.5 : 0.0;
    }
  }
  return wins / pairs;
}

TEST(AurocTest, EqualsThePairCountWithTies) {
  Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 50 + 37 * trial;
    std::vector<float> s(n);
    std::vector<uint8_t> y(n);
    for (int i = 0; i < n; ++i) {
      y[i] = rng.Uniform() < 0.3;
      // Quantised scores: many ties; positives a little higher on average.
      s[i] = std::floor(static_cast<float>(rng.Uniform() * 10 + (y[i] ? 2 : 0))) / 10.0f;
    }
    EXPECT_NEAR(Auroc(s, y), PairCount(s, y), 1e-12) << trial;
  }
}

TEST(AurocTest, PerfectReversedConstantAndDegenerate) {
  const std::vector<float> s = {0.1f, 0.2f, 0.3f, 0.4f};
  EXPECT_DOUBLE_EQ(Auroc(s, std::vector<uint8_t>{0, 0, 1, 1}), 1.0);
  EXPECT_DOUBLE_EQ(Auroc(s, std::vector<uint8_t>{1, 1, 0, 0}), 0.0);
  EXPECT_DOUBLE_EQ(Auroc(std::vector<float>(4, 0.5f), std::vector<uint8_t>{1, 0, 1, 0}), 0.5);
  EXPECT_TRUE(std::isnan(Auroc(s, std::vector<uint8_t>{1, 1, 1, 1})));
  EXPECT_TRUE(std::isnan(Auroc({}, {})));
}

}  // namespace
}  // namespace ngf::eval
