#include "ngf/geometry/farthest_point.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ngf/reference/farthest_point.h"

namespace ngf::geometry {
namespace {

std::vector<Vec3f> RandomCloud(size_t n, uint64_t seed) {
  return reference::RandomTabletopCloud(n, seed);
}

// The fast path equals the reference bit for bit: serial and TBB-parallel sizes, several first
// points, a cloud with clusters of coincident points.
TEST(FarthestPointTest, EqualsTheReference) {
  struct Case {
    size_t n;
    int k;
    uint32_t first;
  };
  for (const Case& c : {Case{5000, 128, 0}, Case{5000, 200, 4321}, Case{40000, 24, 17}}) {
    const std::vector<Vec3f> p = RandomCloud(c.n, c.n + c.first);
    auto fast = FarthestPointSample(p, c.k, c.first);
    ASSERT_TRUE(fast.ok()) << fast.status();
    EXPECT_EQ(*fast, reference::FarthestPointSampleReference(p, c.k, c.first)) << c.n;
    ASSERT_EQ(fast->size(), static_cast<size_t>(c.k));
  }
  std::vector<Vec3f> clustered = RandomCloud(300, 5);
  for (int copy = 0; copy < 3; ++copy) {
    for (int i = 0; i < 100; ++i) clustered.push_back(clustered[i]);
  }
  auto fast = FarthestPointSample(clustered, 150);
  ASSERT_TRUE(fast.ok());
  EXPECT_EQ(*fast, reference::FarthestPointSampleReference(clustered, 150));
}

TEST(FarthestPointTest, SpreadsOutAndStopsAtDistinctPoints) {
  std::vector<Vec3f> line;
  for (int i = 0; i <= 10; ++i) line.emplace_back(0.01f * i, 0, 0);
  auto s = FarthestPointSample(line, 3);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(*s, (std::vector<uint32_t>{0, 10, 5}));  // ends first, then the middle
  // Coverage: no point is farther from the samples than the closest two samples are apart.
  const std::vector<Vec3f> p = RandomCloud(3000, 9);
  auto seeds = FarthestPointSample(p, 64);
  ASSERT_TRUE(seeds.ok());
  float min_pair = std::numeric_limits<float>::infinity(), max_cover = 0;
  for (size_t a = 0; a < seeds->size(); ++a) {
    for (size_t b = a + 1; b < seeds->size(); ++b) {
      min_pair = std::min(min_pair, FpsDistance2(p[(*seeds)[a]], p[(*seeds)[b]]));
    }
  }
  for (const Vec3f& x : p) {
    float nearest = std::numeric_limits<float>::infinity();
    for (uint32_t s : *seeds) nearest = std::min(nearest, FpsDistance2(x, p[s]));
    max_cover = std::max(max_cover, nearest);
  }
  EXPECT_LE(max_cover, min_pair);
  // Three distinct positions, each many times: three samples, not k.
  std::vector<Vec3f> dup;
  for (int i = 0; i < 50; ++i) {
    for (const Vec3f& x : {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)}) dup.push_back(x);
  }
  auto d = FarthestPointSample(dup, 10);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->size(), 3u);
  // More samples than points: every point once.
  auto all = FarthestPointSample(line, 100);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), line.size());
  EXPECT_TRUE(FarthestPointSample({}, 5)->empty());
  EXPECT_TRUE(FarthestPointSample(line, 0)->empty());
}

TEST(FarthestPointTest, BadArgumentsAreRefused) {
  std::vector<Vec3f> p = RandomCloud(10, 1);
  auto neg = FarthestPointSample(p, -1);
  ASSERT_FALSE(neg.ok());
  EXPECT_NE(neg.status().message().find("k=-1"), std::string::npos) << neg.status();
  auto first = FarthestPointSample(p, 3, 10);
  ASSERT_FALSE(first.ok());
  EXPECT_NE(first.status().message().find("first=10 outside [0, 10)"), std::string::npos)
      << first.status();
  p[7].y() = std::nanf("");
  auto nan = FarthestPointSample(p, 3);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("point 7 is not finite"), std::string::npos)
      << nan.status();
}

}  // namespace
}  // namespace ngf::geometry
