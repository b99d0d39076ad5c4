#include "ngf/mapping/keyframes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ngf::mapping {
namespace {

TEST(KeyframeTest, FromFrameQuantisesDepthAndTargetCompactly) {
  RgbdFrame f;
  f.intrinsics = *CameraIntrinsics::RealSenseD435().Downsampled(16);
  const int W = f.intrinsics.width, H = f.intrinsics.height;
  f.T_W_C = LookAt(Vec3d(0.3, 0, 0.3), Vec3d(0, 0, 0));
  f.depth_m = DepthImage(W, H, 1, 0.0f);
  f.rgb = ColorImage(W, H, 3, 7);
  f.label = LabelImage(W, H, 1, 1);
  FloatImage g(W, H, 1, 0.0f);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      f.depth_m.at(u, v) = 0.2f + 0.0001234f * (u + W * v);
      g.at(u, v) = static_cast<float>(u) / (W - 1);
    }
  }
  f.depth_m.at(0, 0) = 0.0f;   // no depth stays none
  f.depth_m.at(1, 0) = 20.0f;  // beyond 16.38 m: stored as none
  const Keyframe kf = Keyframe::FromFrame(f, g);
  EXPECT_EQ(kf.depth_m(0, 0), 0.0f);
  EXPECT_EQ(kf.depth_m(1, 0), 0.0f);
  float max_depth_err = 0, max_g_err = 0;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      if (v == 0 && u < 2) continue;
      max_depth_err = std::max(max_depth_err, std::abs(kf.depth_m(u, v) - f.depth_m.at(u, v)));
      max_g_err = std::max(max_g_err, std::abs(kf.graspness(u, v) - g.at(u, v)));
    }
  }
  EXPECT_LE(max_depth_err, 0.5f * kKeyframeDepthUnit_m + 1e-6f);
  EXPECT_LE(max_g_err, 0.5f / 65535.0f + 1e-7f);
  EXPECT_EQ(kf.graspness(W - 1, 0), 1.0f);
  EXPECT_TRUE(kf.rgb == f.rgb);
  EXPECT_EQ(kf.bytes(), static_cast<size_t>(7 * W * H));
  EXPECT_TRUE(kf.T_W_C.MaxAbsDiff(f.T_W_C) == 0.0);
  EXPECT_FALSE(Keyframe::FromFrame(f, {}).has_graspness());
}

// A point is observed by a keyframe that sees it at most `behind_m` behind its measured depth.
TEST(ObservationCounterTest, CountsTheKeyframesThatSawAPoint) {
  RgbdFrame f;
  f.intrinsics = *CameraIntrinsics::RealSenseD435().Downsampled(16);
  f.T_W_C = LookAt(Vec3d(0, 0, 0.5), Vec3d(0, 0, 0), Vec3d::UnitY());        // looking down
  f.depth_m = DepthImage(f.intrinsics.width, f.intrinsics.height, 1, 0.5f);  // the plane z = 0
  f.rgb = ColorImage(f.intrinsics.width, f.intrinsics.height, 3, 0);
  std::vector<Keyframe> keyframes = {Keyframe::FromFrame(f, {})};
  const ObservationCounter one(keyframes, 0.04f);
  EXPECT_EQ(one.num_keyframes(), 1);
  EXPECT_EQ(one.Count(Vec3d(0, 0, 0.2)), 1);    // free space in front of the plane
  EXPECT_EQ(one.Count(Vec3d(0, 0, -0.03)), 1);  // within the band behind it
  EXPECT_EQ(one.Count(Vec3d(0, 0, -0.06)), 0);  // hidden behind it
  EXPECT_EQ(one.Count(Vec3d(2.0, 0, 0.0)), 0);  // outside the image
  EXPECT_EQ(one.Count(Vec3d(0, 0, 0.8)), 0);    // behind the camera
  keyframes.push_back(keyframes[0]);
  const ObservationCounter two(keyframes, 0.04f);
  EXPECT_EQ(two.Count(Vec3d(0, 0, 0.2)), 2);
}

}  // namespace
}  // namespace ngf::mapping
