#include "ngf/grasp/grasp_seeds.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "ngf/geometry/mesh_ops.h"

namespace ngf::grasp {
namespace {

// A sphere of radius 5 cm whose graspness rises with height: z/r mapped to [0, 1].
TriangleMesh GraspableSphere() {
  TriangleMesh m = geometry::MakeSphere(Vec3f(0, 0, 0.05f), 0.05f, 24, 48);
  std::vector<float> g(m.vertices.size());
  for (size_t i = 0; i < g.size(); ++i) g[i] = m.vertices[i].z() / 0.1f;
  m.vertex_scalars.emplace_back("graspness", std::move(g));
  return m;
}

TEST(GraspSeedsTest, ThresholdedFarthestPointSeedsFromTheMostGraspableVertex) {
  const TriangleMesh m = GraspableSphere();
  GraspSeedConfig c;
  c.threshold = 0.5f;
  c.max_seeds = 64;
  auto seeds = SampleGraspSeeds(m, c);
  ASSERT_TRUE(seeds.ok()) << seeds.status();
  ASSERT_EQ(seeds->size(), 64u);
  const std::vector<float>& g = *m.FindScalar("graspness");
  const float top = *std::max_element(g.begin(), g.end());
  EXPECT_EQ((*seeds)[0].graspness, top);  // FPS starts at the most graspable vertex
  std::set<uint32_t> distinct;
  for (const GraspSeed& s : *seeds) {
    EXPECT_GE(s.graspness, 0.5f);
    EXPECT_EQ(s.point_W, m.vertices[s.vertex]);
    EXPECT_NEAR(s.normal_W.norm(), 1.0f, 1e-4f);
    // Outward: along the direction from the sphere's centre.
    EXPECT_GT(s.normal_W.dot(s.point_W - Vec3f(0, 0, 0.05f)), 0.0f);
    distinct.insert(s.vertex);
  }
  EXPECT_EQ(distinct.size(), seeds->size());
  // Fewer candidates than max_seeds: every candidate once.
  c.threshold = 0.99f;
  auto few = SampleGraspSeeds(m, c);
  ASSERT_TRUE(few.ok());
  const size_t above = std::count_if(g.begin(), g.end(), [](float x) { return x >= 0.99f; });
  EXPECT_EQ(few->size(), above);
}

TEST(GraspSeedsTest, NothingAboveTheThresholdIsAnEmptyResult) {
  TriangleMesh m = GraspableSphere();
  for (float& x : m.vertex_scalars[0].second) x *= 0.05f;  // all below 0.1
  auto seeds = SampleGraspSeeds(m);
  ASSERT_TRUE(seeds.ok()) << seeds.status();
  EXPECT_TRUE(seeds->empty());
  TriangleMesh empty;
  empty.vertex_scalars.emplace_back("graspness", std::vector<float>{});
  EXPECT_TRUE(SampleGraspSeeds(empty)->empty());
}

TEST(GraspSeedsTest, MissingOrBadGraspnessAndBadConfigsAreRefused) {
  TriangleMesh m = GraspableSphere();
  TriangleMesh none = m;
  none.vertex_scalars.clear();
  auto a = SampleGraspSeeds(none);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("no 'graspness' scalar"), std::string::npos) << a.status();
  m.vertex_scalars[0].second[12] = std::nanf("");
  auto b = SampleGraspSeeds(m);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("vertex 12 is nan"), std::string::npos) << b.status();
  GraspSeedConfig c;
  c.threshold = 2;
  auto d = SampleGraspSeeds(GraspableSphere(), c);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("threshold=2"), std::string::npos) << d.status();
  c = {};
  c.max_seeds = 0;
  EXPECT_FALSE(SampleGraspSeeds(GraspableSphere(), c).ok());
}

}  // namespace
}  // namespace ngf::grasp
