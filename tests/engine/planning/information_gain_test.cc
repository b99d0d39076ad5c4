#include "ngf/planning/information_gain.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace ngf::planning {
namespace {

TEST(GraspnessInconsistencyTest, BinarizedMeanOverTheDepthMask) {
  DepthImage d(4, 1, 1, 0.5f);
  d.at(3, 0) = 0;  // outside the mask
  FloatImage rendered(4, 1, 1, 0.0f), pseudo(4, 1, 1, 0.0f);
  rendered.at(0, 0) = 0.5f;  // disagree (0.5 > 0.1, pseudo 0)
  pseudo.at(1, 0) = 0.2f;    // disagree
  rendered.at(2, 0) = 0.05f;
  pseudo.at(2, 0) = 0.09f;   // both below 0.1: agree
  rendered.at(3, 0) = 1.0f;  // masked out
  auto g = GraspnessInconsistency(d, rendered, pseudo, GainForm::kBinarizedMean);
  ASSERT_TRUE(g.ok());
  EXPECT_DOUBLE_EQ(*g, 2.0 / 3);
  auto e = GraspnessInconsistency(d, rendered, pseudo, GainForm::kEq6);
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(*e, std::fabs((0.5 + 0.05) - (0.2 + 0.09)) / 4, 1e-7);
  // Identical maps: no gain.
  EXPECT_DOUBLE_EQ(*GraspnessInconsistency(d, rendered, rendered, GainForm::kBinarizedMean), 0.0);
}

TEST(GraspnessInconsistencyTest, NoDepthIsNaNAndSizesMustMatch) {
  DepthImage d(3, 2, 1, 0.0f);
  FloatImage a(3, 2, 1, 0.3f);
  EXPECT_TRUE(std::isnan(*GraspnessInconsistency(d, a, a, GainForm::kBinarizedMean)));
  FloatImage small(2, 2, 1, 0.0f);
  auto bad = GraspnessInconsistency(d, a, small, GainForm::kEq6);
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), ::testing::HasSubstr("2x2x1"));
  EXPECT_EQ(*ParseGainForm("eq6"), GainForm::kEq6);
  EXPECT_FALSE(ParseGainForm("sum").ok());
}

}  // namespace
}  // namespace ngf::planning
