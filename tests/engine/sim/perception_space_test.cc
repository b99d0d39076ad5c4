#include "ngf/sim/perception_space.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace ngf::sim {
namespace {

TEST(PerceptionSpaceTest, Has256PosesLookingAtTarget) {
  auto space = PerceptionSpace::Create();
  ASSERT_TRUE(space.ok()) << space.status();
  ASSERT_EQ(space->size(), 256);
  const Vec3d target = space->config().target_W;
  for (int i = 0; i < space->size(); ++i) {
    const SE3& T = space->pose(i);
    EXPECT_NEAR((T.t() - target).norm(), 0.5, 1e-9);
    EXPECT_GT(T.t().z(), 0.2) << "view " << i << " is below the quarter sphere";
    EXPECT_LT((T.R().col(2) - (target - T.t()).normalized()).norm(), 1e-9);
    EXPECT_LT(T.R().col(1).z(), 0.0) << "image up must point up, view " << i;
    EXPECT_NEAR(T.R().determinant(), 1.0, 1e-12);
    // Quarter sphere: azimuth within [-90, 90] degrees (x >= target x).
    EXPECT_GE(T.t().x() - target.x(), -1e-9);
  }
}

TEST(PerceptionSpaceTest, RingPropertyNineToElevenCentimetres) {
  auto space = PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  int with_five = 0;
  for (int i = 0; i < space->size(); ++i) {
    const auto n = space->Neighbors(i, 0.09, 0.11);
    EXPECT_GE(n.size(), 3u) << "view " << i << " has only " << n.size() << " ring neighbours";
    if (n.size() >= 5) ++with_five;
  }
  EXPECT_GT(with_five, space->size() / 2) << "only " << with_five << " views have >= 5";
}

TEST(PerceptionSpaceTest, OrderedAsContinuousTrajectory) {
  auto space = PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  double max_step = 0;
  for (int i = 1; i < space->size(); ++i) {
    max_step = std::max(max_step, (space->pose(i).t() - space->pose(i - 1).t()).norm());
  }
  // Consecutive poses are neighbours along a ring or the turn to the next ring.
  EXPECT_LT(max_step, 0.08);
}

TEST(PerceptionSpaceTest, RejectsBadConfigAndIndex) {
  PerceptionSpaceConfig c;
  c.num_rings = 20;  // top ring beyond 90 degrees
  auto bad = PerceptionSpace::Create(c);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("elevation"), std::string::npos);
  auto space = PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  auto p = space->Pose(256);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("256"), std::string::npos);
}

}  // namespace
}  // namespace ngf::sim

namespace ngf::sim {
namespace {

TEST(PerceptionSpaceWalkTest, RandomWalkStepsOnTheRingWithoutRevisiting) {
  auto space = PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  auto walk = space->RandomWalk(0, 10, 7);
  ASSERT_TRUE(walk.ok()) << walk.status();
  ASSERT_EQ(walk->size(), 11u);
  EXPECT_EQ((*walk)[0], 0);
  for (size_t i = 1; i < walk->size(); ++i) {
    const double d = (space->pose((*walk)[i]).t() - space->pose((*walk)[i - 1]).t()).norm();
    EXPECT_GE(d, 0.09);
    EXPECT_LE(d, 0.11);
  }
  std::vector<int> sorted = *walk;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::unique(sorted.begin(), sorted.end()), sorted.end());
  EXPECT_EQ(*space->RandomWalk(0, 10, 7), *walk);  // seeded
  EXPECT_FALSE(space->RandomWalk(999, 3, 0).ok());
}

}  // namespace
}  // namespace ngf::sim
