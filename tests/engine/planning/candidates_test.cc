#include "ngf/planning/candidates.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "ngf/core/random.h"
#include "ngf/sim/perception_space.h"

namespace ngf::planning {
namespace {

using ::testing::HasSubstr;

TEST(RingCandidatesTest, EqualsBruteForceOnThePerceptionSpace) {
  auto space = sim::PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  Rng rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const int current = static_cast<int>(rng.UniformInt(space->size()));
    std::vector<int> visited = {current};
    for (int k = 0; k < 5; ++k) visited.push_back(static_cast<int>(rng.UniformInt(space->size())));
    auto ring = RingCandidates(space->poses(), space->pose(current), visited);
    ASSERT_TRUE(ring.ok()) << ring.status();
    std::vector<int> expected;  // brute force: every pose, the released code's strict test
    for (int j = 0; j < space->size(); ++j) {
      if (std::find(visited.begin(), visited.end(), j) != visited.end()) continue;
      const double d = (space->pose(j).t() - space->pose(current).t()).norm();
      if (std::fabs(d - 0.10) < 0.01) expected.push_back(j);
    }
    std::vector<int> got;
    for (const CandidateView& c : *ring) {
      got.push_back(c.view_index);
      EXPECT_EQ(c.T_W_C.MaxAbsDiff(space->pose(c.view_index)), 0.0);
    }
    EXPECT_EQ(got, expected);
    // The perception space's own neighbour list, less the visited views, is the same set.
    std::vector<int> neighbours = space->Neighbors(current);
    std::erase_if(neighbours, [&](int j) {
      return std::find(visited.begin(), visited.end(), j) != visited.end();
    });
    std::sort(neighbours.begin(), neighbours.end());
    EXPECT_EQ(got, neighbours);
  }
}

TEST(RingCandidatesTest, HandlesEmptyResultsAndBadInput) {
  auto space = sim::PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  // Every view visited: no candidate.
  std::vector<int> all(space->size());
  for (int i = 0; i < space->size(); ++i) all[i] = i;
  auto none = RingCandidates(space->poses(), space->pose(0), all);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  EXPECT_TRUE(RingCandidates({}, space->pose(0), {})->empty());
  EXPECT_THAT(RingCandidates(space->poses(), space->pose(0), {256}).status().message(),
              HasSubstr("visited view 256"));
  EXPECT_THAT(RingCandidates(space->poses(), space->pose(0), {}, {.step_m = -1}).status().message(),
              HasSubstr("step_m"));
}

TEST(CapCandidatesTest, PosesAreAStepAwayOnTheSphereLookingAtTheCentre) {
  const Vec3d center(0, 0, 0.02);
  const SE3 current = LookAt(Vec3d(0.3, 0.1, 0.4), center);
  const double radius = (current.t() - center).norm();
  auto cap = CapCandidates(current, {.center_W = center, .step_m = 0.1, .count = 16});
  ASSERT_TRUE(cap.ok()) << cap.status();
  ASSERT_EQ(cap->size(), 16u);
  for (const CandidateView& c : *cap) {
    EXPECT_NEAR((c.T_W_C.t() - current.t()).norm(), 0.1, 1e-9);
    EXPECT_NEAR((c.T_W_C.t() - center).norm(), radius, 1e-9);
    const Vec3d forward = c.T_W_C.R().col(2);
    EXPECT_NEAR(forward.dot((center - c.T_W_C.t()).normalized()), 1.0, 1e-9);
    EXPECT_NEAR(c.T_W_C.R().col(0).z(), 0.0, 1e-9);  // image x horizontal
    EXPECT_EQ(c.view_index, -1);
  }
  // Elevation and reachability filters, and zero candidates.
  auto high = CapCandidates(current, {.center_W = center, .min_elevation_rad = 0.85});
  ASSERT_TRUE(high.ok());
  EXPECT_LT(high->size(), 16u);
  for (const CandidateView& c : *high) {
    EXPECT_GE(std::asin((c.T_W_C.t() - center).normalized().z()), 0.85 - 1e-9);
  }
  auto boxed = CapCandidates(
      current,
      {.center_W = center, .reachable_centers = Bounds3d(Vec3d(0.3, -1, -1), Vec3d(1, 1, 1))});
  ASSERT_TRUE(boxed.ok());
  for (const CandidateView& c : *boxed) EXPECT_GE(c.T_W_C.t().x(), 0.3);
  EXPECT_LT(boxed->size(), 16u);
  EXPECT_TRUE(CapCandidates(current, {.count = 0})->empty());
  EXPECT_EQ(CapCandidates(current, {.count = 1})->size(), 1u);
  EXPECT_THAT(CapCandidates(current, {.step_m = 5}).status().message(), HasSubstr("step_m"));
  EXPECT_THAT(CapCandidates(LookAt(center + Vec3d(0, 0, 1e-9), center + Vec3d(1, 0, 0)),
                            {.center_W = center})
                  .status()
                  .message(),
              HasSubstr("centre"));
  // Straight above the centre: still valid rotations.
  auto top = CapCandidates(LookAt(Vec3d(0, 0, 0.5), center, Vec3d::UnitY()), {.center_W = center});
  ASSERT_TRUE(top.ok()) << top.status();
  EXPECT_TRUE(ValidateCandidates(*top).ok());
}

TEST(ValidateCandidatesTest, NamesTheBadCandidate) {
  std::vector<CandidateView> c(3);
  c[2].T_W_C.t().x() = std::nan("");
  EXPECT_THAT(ValidateCandidates(c).message(), HasSubstr("candidate 2"));
  c[2].T_W_C = SE3();
  c[1].T_W_C.R() *= 2.0;
  EXPECT_THAT(ValidateCandidates(c).message(), HasSubstr("candidate 1"));
}

}  // namespace
}  // namespace ngf::planning
