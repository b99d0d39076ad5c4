#include "ngf/core/sdf_grid.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

namespace ngf {
namespace {

using ::testing::HasSubstr;

TEST(SdfGridTest, RoundToSdfTextKeepsSixSignificantDigits) {
  EXPECT_EQ(RoundToSdfText(0.0123456789), 0.0123457);
  EXPECT_EQ(RoundToSdfText(-1.23456789e-7), -1.23457e-7);
  EXPECT_EQ(RoundToSdfText(100.0), 100.0);
  EXPECT_EQ(RoundToSdfText(RoundToSdfText(0.7071067811)), RoundToSdfText(0.7071067811));
}

TEST(SdfGridTest, IndexIsXFastestAndValidateNamesTheField) {
  SdfGrid g;
  g.dims = Vec3i(4, 3, 2);
  g.dx = 0.5;
  g.origin = Vec3d(1, 2, 3);
  g.values.assign(24, 0.0);
  EXPECT_EQ(g.Index(1, 0, 0), 1u);
  EXPECT_EQ(g.Index(0, 1, 0), 4u);
  EXPECT_EQ(g.Index(0, 0, 1), 12u);
  EXPECT_EQ(g.NodePosition(2, 1, 1), Vec3d(2, 2.5, 3.5));
  EXPECT_TRUE(g.Validate().ok());
  SdfGrid bad = g;
  bad.dims.y() = 0;
  EXPECT_THAT(bad.Validate().message(), HasSubstr("dims[1] = 0"));
  bad = g;
  bad.dx = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(bad.Validate().message(), HasSubstr("dx"));
  bad = g;
  bad.values[5] = std::numeric_limits<double>::infinity();
  EXPECT_THAT(bad.Validate().message(), HasSubstr("value 5"));
  bad = g;
  bad.values.pop_back();
  EXPECT_THAT(bad.Validate().message(), HasSubstr("23 values for 24 nodes"));
}

}  // namespace
}  // namespace ngf
