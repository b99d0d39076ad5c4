#include "ngf/render/samplers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "ngf/render/rays.h"

namespace ngf::render {
namespace {

TEST(SamplersTest, StratifiedStaysInRangeSortedAndSeeded) {
  Rng a(3), b(3);
  std::vector<float> x(32), y(32), even(32);
  StratifiedSamples(0.2f, 0.9f, &a, absl::MakeSpan(x));
  StratifiedSamples(0.2f, 0.9f, &b, absl::MakeSpan(y));
  StratifiedSamples(0.2f, 0.9f, nullptr, absl::MakeSpan(even));
  EXPECT_EQ(x, y);
  EXPECT_TRUE(std::is_sorted(x.begin(), x.end()));
  EXPECT_GE(x.front(), 0.2f);
  EXPECT_LE(x.back(), 0.9f);
  EXPECT_FLOAT_EQ(even.front(), 0.2f);
  EXPECT_FLOAT_EQ(even.back(), 0.9f);
  EXPECT_NE(x, even);
}

TEST(SamplersTest, NearSurfaceBand) {
  std::vector<float> t(8);
  NearSurfaceSamples(0.5f, 0.04f, absl::MakeSpan(t));
  EXPECT_FLOAT_EQ(t.front(), 0.44f);
  EXPECT_FLOAT_EQ(t.back(), 0.56f);
}

TEST(SamplersTest, ImportanceFollowsWeights) {
  std::vector<float> tc(32), w(32, 0.0f);
  EvenSamples(0.0f, 1.0f, absl::MakeSpan(tc));
  w[20] = 1.0f;  // all mass in the bin around t ≈ 0.645
  std::vector<float> out(64);
  Rng rng(1);
  ImportanceSamples(tc, w, &rng, absl::MakeSpan(out));
  EXPECT_TRUE(std::is_sorted(out.begin(), out.end()));
  int inside = 0;
  const float lo = 0.5f * (tc[19] + tc[20]), hi = 0.5f * (tc[20] + tc[21]);
  for (float t : out) inside += (t >= lo && t <= hi);
  EXPECT_GE(inside, 58);
}

TEST(RaysTest, BoxIntersectionAndPixelRays) {
  const Bounds3f box(Vec3f(-0.5f, -0.5f, -0.01f), Vec3f(0.5f, 0.5f, 0.3f));
  float t0, t1;
  ASSERT_TRUE(IntersectBox(Vec3f(0, 0, 1), Vec3f(0, 0, -1), box, &t0, &t1));
  EXPECT_FLOAT_EQ(t0, 0.7f);
  EXPECT_FLOAT_EQ(t1, 1.01f);
  EXPECT_FALSE(IntersectBox(Vec3f(2, 0, 1), Vec3f(0, 0, -1), box, &t0, &t1));
  ASSERT_TRUE(IntersectBox(Vec3f(0, 0, 0.1f), Vec3f(1, 0, 0), box, &t0, &t1));
  EXPECT_FLOAT_EQ(t0, 0.0f);  // starting inside
  const CameraIntrinsics K = *CameraIntrinsics::RealSenseD435().Downsampled(8);
  const SE3 T = LookAt(Vec3d(0.4, 0, 0.4), Vec3d(0, 0, 0));
  const auto rays = CameraRays(K, T);
  ASSERT_EQ(rays.size(), static_cast<size_t>(K.width * K.height));
  // The z-depth of a point along a ray equals its parameter t.
  const Ray& r = rays[37 * K.width + 11];
  EXPECT_EQ(r.pixel, 37u * K.width + 11);
  const Vec3d p_W = (r.origin + 0.3f * r.direction).cast<double>();
  EXPECT_NEAR((T.inverse() * p_W).z(), 0.3, 1e-6);
}

}  // namespace
}  // namespace ngf::render
