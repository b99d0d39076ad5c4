#include "ngf/geometry/point_index.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "ngf/core/random.h"

namespace ngf::geometry {
namespace {

TEST(PointIndexTest, NearestEqualsBruteForce) {
  Rng rng(1);
  for (float cell : {0.002f, 0.01f, 0.05f}) {
    std::vector<Vec3f> pts;
    for (int i = 0; i < 3000; ++i) {
      // Clustered points plus a sparse background.
      const float s = i % 3 == 0 ? 0.3f : 0.02f;
      pts.emplace_back(s * rng.UniformF(), s * rng.UniformF(), s * rng.UniformF());
    }
    const PointIndex index(pts, cell);
    for (int q = 0; q < 500; ++q) {
      const Vec3f p(rng.Uniform(-0.2, 0.5), rng.Uniform(-0.2, 0.5), rng.Uniform(-0.2, 0.5));
      float d_fast, d_ref;
      const int64_t fast = index.Nearest(p, &d_fast);
      const int64_t ref = NearestBruteForce(pts, p, &d_ref);
      ASSERT_EQ(fast, ref) << "cell " << cell << " query " << q;
      ASSERT_FLOAT_EQ(d_fast, d_ref);
    }
  }
}

TEST(PointIndexTest, RadiusQueryAndLimits) {
  Rng rng(2);
  std::vector<Vec3f> pts;
  for (int i = 0; i < 1000; ++i) pts.emplace_back(rng.UniformF(), rng.UniformF(), rng.UniformF());
  const PointIndex index(pts, 0.05f);
  const Vec3f q(0.5f, 0.5f, 0.5f);
  std::vector<uint32_t> got;
  index.WithinRadius(q, 0.2f, &got);
  std::sort(got.begin(), got.end());
  std::vector<uint32_t> expect;
  for (uint32_t i = 0; i < pts.size(); ++i) {
    if ((pts[i] - q).norm() <= 0.2f) expect.push_back(i);
  }
  EXPECT_EQ(got, expect);
  float d;
  EXPECT_EQ(index.Nearest(Vec3f(5, 5, 5), &d, 0.1f), -1);
  EXPECT_TRUE(std::isinf(d));
  const PointIndex empty({}, 0.01f);
  EXPECT_EQ(empty.Nearest(q), -1);
}

}  // namespace
}  // namespace ngf::geometry
