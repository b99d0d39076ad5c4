#include "ngf/planning/ranking.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ngf::planning {
namespace {

TEST(RankingTest, AverageRanksShareTiesAndPutNaNLowest) {
  const std::vector<double> r = AverageRanks({0.5, std::nan(""), 0.2, 0.5, 0.9});
  EXPECT_EQ(r, (std::vector<double>{3.5, 1, 2, 3.5, 5}));
}

TEST(RankingTest, SpearmanRho) {
  EXPECT_DOUBLE_EQ(*SpearmanRho({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0);
  EXPECT_DOUBLE_EQ(*SpearmanRho({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  // One swap of neighbours among 5: 1 − 6·2/(5·24) = 0.9.
  EXPECT_NEAR(*SpearmanRho({1, 2, 3, 4, 5}, {1, 2, 3, 5, 4}), 0.9, 1e-12);
  EXPECT_TRUE(std::isnan(*SpearmanRho({1, 1, 1}, {1, 2, 3})));
  EXPECT_FALSE(SpearmanRho({1}, {1}).ok());
  EXPECT_FALSE(SpearmanRho({1, 2}, {1, 2, 3}).ok());
}

}  // namespace
}  // namespace ngf::planning
