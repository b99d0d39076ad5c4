#include "ngf/graspness/model_input.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "ngf/core/se3.h"

namespace ngf::graspness {
namespace {

// The camera 0.5 m above the table looking down; a 5 cm box top at pixels [24, 40) × [16, 32).
RgbdFrame BoxFrame() {
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics{64, 48, 60.0, 60.0, 31.5, 23.5};
  f.T_W_C = LookAt(Vec3d(0, 0, 0.5), Vec3d(0, 0, 0), Vec3d::UnitY());
  f.depth_m = DepthImage(64, 48, 1, 0.5f);
  for (int v = 16; v < 32; ++v) {
    for (int u = 24; u < 40; ++u) f.depth_m.at(u, v) = 0.45f;
  }
  f.depth_m.at(2, 2) = 0;  // a hole
  return f;
}

TEST(GraspnessInputTest, ChannelsAreDepthHeightAndCameraNormals) {
  auto in = PrepareGraspnessInput(BoxFrame());
  ASSERT_TRUE(in.ok()) << in.status();
  const size_t plane = 64 * 48;
  ASSERT_EQ(in->size(), kGraspnessInputChannels * plane);
  auto at = [&](int c, int u, int v) { return (*in)[c * plane + v * 64 + u]; };
  EXPECT_FLOAT_EQ(at(0, 32, 24), 0.45f);
  EXPECT_NEAR(at(1, 32, 24), 0.05f, 1e-5f);  // box top 5 cm above the table
  EXPECT_NEAR(at(1, 5, 40), 0.0f, 1e-5f);    // table
  // Looking straight down at flat surfaces: the normal faces the camera, -z in C.
  EXPECT_NEAR(at(2, 32, 24), 0.0f, 1e-5f);
  EXPECT_NEAR(at(3, 32, 24), 0.0f, 1e-5f);
  EXPECT_NEAR(at(4, 32, 24), -1.0f, 1e-5f);
  // No depth: every channel 0; across the box's rim: no normal.
  for (int c = 0; c < kGraspnessInputChannels; ++c) EXPECT_EQ(at(c, 2, 2), 0.0f) << c;
  EXPECT_EQ(at(4, 24, 24), 0.0f);
  EXPECT_NEAR(at(1, 24, 24), 0.05f, 1e-5f);  // the rim still has its height
}

TEST(GraspnessInputTest, BadDepthIsRefused) {
  RgbdFrame f = BoxFrame();
  f.depth_m.at(7, 9) = std::numeric_limits<float>::infinity();
  auto in = PrepareGraspnessInput(f);
  ASSERT_FALSE(in.ok());
  EXPECT_NE(in.status().message().find("pixel (7, 9) is inf"), std::string::npos) << in.status();
}

}  // namespace
}  // namespace ngf::graspness
