#include "ngf/render/samplers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "ngf/geometry/mesh_ops.h"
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

namespace ngf::render {
namespace {

TEST(GuidedRaySamplesTest, DepthGuideMatchesTheTrainingLayout) {
  float t[40], strat[32], near[8], merged[40];
  GuidedRaySamples(0.1f, 1.0f, 0.5f, 32, 8, 0.04f, nullptr, absl::MakeSpan(t));
  EvenSamples(0.1f, 0.6f, absl::MakeSpan(strat));  // 1.2 · 0.5
  NearSurfaceSamples(0.5f, 0.04f, absl::MakeSpan(near));
  MergeSorted(strat, near, absl::MakeSpan(merged));
  for (int i = 0; i < 40; ++i) EXPECT_EQ(t[i], merged[i]) << i;
  EXPECT_FLOAT_EQ(near[0], 0.44f);
  EXPECT_FLOAT_EQ(near[7], 0.56f);
  // No guide: stratified over the whole interval.
  GuidedRaySamples(0.1f, 1.0f, 0.0f, 32, 8, 0.04f, nullptr, absl::MakeSpan(t));
  EXPECT_FLOAT_EQ(t[0], 0.1f);
  EXPECT_FLOAT_EQ(t[39], 1.0f);
  // With an Rng the samples stay sorted and inside the interval.
  Rng rng(4);
  GuidedRaySamples(0.1f, 1.0f, 0.5f, 32, 8, 0.04f, &rng, absl::MakeSpan(t));
  EXPECT_TRUE(std::is_sorted(t, t + 40));
  EXPECT_GE(t[0], 0.1f);
  EXPECT_LE(t[39], 0.6f);  // the stratified part ends at 1.2 · 0.5
}

TEST(SurfaceGuideDepthsTest, HitsInsideTheRangeOnly) {
  auto box = std::make_shared<const TriangleMesh>(
      geometry::MakeBox(Vec3f(-0.1f, -0.1f, -0.1f), Vec3f(0.1f, 0.1f, 0.0f)));
  auto scene = *geometry::RayScene::FromMesh(box);
  // Three rays straight down from z = 0.5 (hit at t = 0.5), one that misses.
  const std::vector<Vec3f> o = {Vec3f(0, 0, 0.5f), Vec3f(0.05f, 0, 0.5f), Vec3f(0, 0, 0.5f),
                                Vec3f(1, 1, 0.5f)};
  const std::vector<Vec3f> d(4, Vec3f(0, 0, -1));
  const std::vector<float> t0 = {0.0f, 0.0f, 0.6f, 0.0f}, t1 = {1.0f, 1.0f, 1.0f, 1.0f};
  float g[4];
  SurfaceGuideDepths(*scene, o, d, t0, t1, absl::MakeSpan(g));
  EXPECT_NEAR(g[0], 0.5f, 1e-6);
  EXPECT_NEAR(g[1], 0.5f, 1e-6);
  EXPECT_EQ(g[2], 0.0f);  // the hit lies before t0
  EXPECT_EQ(g[3], 0.0f);  // miss
}

}  // namespace
}  // namespace ngf::render
