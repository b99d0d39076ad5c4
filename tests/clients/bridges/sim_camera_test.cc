#include "ngf/bridges/sim_camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "ngf/sim/object_library.h"
#include "ngf/sim/scene_generator.h"
#include "testing/test_paths.h"

namespace ngf::bridges {
namespace {

std::shared_ptr<const sim::SimWorld> World() {
  static std::shared_ptr<const sim::SimWorld> world = [] {
    auto lib = sim::ObjectLibrary::Load(testing::ObjectsDir());
    EXPECT_TRUE(lib.ok()) << lib.status();
    if (!lib.ok()) return std::shared_ptr<const sim::SimWorld>();
    auto scene = sim::GenerateScene(**lib, 100, 0);
    EXPECT_TRUE(scene.ok()) << scene.status();
    if (!scene.ok()) return std::shared_ptr<const sim::SimWorld>();
    auto w = sim::SimWorld::Create(*lib, *scene);
    EXPECT_TRUE(w.ok()) << w.status();
    return w.ok() ? *w : nullptr;
  }();
  return world;
}

sim::SensorConfig Config(bool noise) {
  sim::SensorConfig c;
  c.intrinsics = *CameraIntrinsics::RealSenseD435().Downsampled(4);
  c.noise = noise;
  return c;
}

SE3 Pose(double angle) {
  return LookAt(Vec3d(0.45 * std::cos(angle), 0.45 * std::sin(angle), 0.5), Vec3d::Zero());
}

int ValidPixels(const DepthImage& depth) {
  int n = 0;
  for (float d : depth.vector()) n += d > 0;
  return n;
}

TEST(SimCameraTest, CapturesEqualDirectSensorRendersWithRunningSeed) {
  ASSERT_NE(World(), nullptr);
  SimCamera camera(World(), Config(true));
  EXPECT_EQ(camera.kind(), "sim");
  const sim::RgbdSensor sensor(Config(true));
  for (int k = 0; k < 3; ++k) {
    const SE3 pose = Pose(0.7 * k);
    auto captured = camera.Capture(pose);
    ASSERT_TRUE(captured.ok()) << captured.status();
    auto direct = sensor.Render(*World(), pose, k);
    ASSERT_TRUE(direct.ok()) << direct.status();
    EXPECT_FALSE(captured->has_pose);
    EXPECT_EQ(captured->frame.T_W_C.MaxAbsDiff(pose), 0.0);
    EXPECT_EQ(captured->frame.intrinsics, Config(true).intrinsics);
    EXPECT_TRUE(captured->frame.depth_m == direct->depth_m) << "capture " << k;
    EXPECT_TRUE(captured->frame.rgb == direct->rgb) << "capture " << k;
    EXPECT_TRUE(captured->frame.label == direct->label) << "capture " << k;
    EXPECT_GT(ValidPixels(captured->frame.depth_m), 1000);
    EXPECT_TRUE(captured->frame.Validate().ok());
  }
  EXPECT_EQ(camera.next_frame_seed(), 3u);
}

TEST(SimCameraTest, FrameSeedIsConfigurableAndSelectsTheNoise) {
  ASSERT_NE(World(), nullptr);
  SimCamera camera(World(), Config(true));
  camera.set_next_frame_seed(41);
  const SE3 pose = Pose(0.3);
  auto a = camera.Capture(pose);
  auto b = camera.Capture(pose);
  ASSERT_TRUE(a.ok() && b.ok());
  auto direct = sim::RgbdSensor(Config(true)).Render(*World(), pose, 41);
  ASSERT_TRUE(direct.ok());
  EXPECT_TRUE(a->frame.depth_m == direct->depth_m);
  EXPECT_FALSE(a->frame.depth_m == b->frame.depth_m) << "seeds 41 and 42 gave the same noise";
}

TEST(SimCameraTest, NoiseFreeCaptureIsTheRayCastDepth) {
  ASSERT_NE(World(), nullptr);
  SimCamera noisy(World(), Config(true));
  SimCamera clean(World(), Config(false));
  const SE3 pose = Pose(1.1);
  auto c = clean.Capture(pose);
  auto direct = sim::RgbdSensor(Config(false)).Render(*World(), pose, 1234);
  ASSERT_TRUE(c.ok() && direct.ok());
  EXPECT_TRUE(c->frame.depth_m == direct->depth_m) << "noise-free depth must not depend on seed";
  auto n = noisy.Capture(pose);
  ASSERT_TRUE(n.ok());
  EXPECT_FALSE(n->frame.depth_m == c->frame.depth_m);
}

TEST(SimCameraTest, WithoutAWorldCaptureFails) {
  SimCamera camera(nullptr, Config(false));
  auto captured = camera.Capture(SE3());
  EXPECT_EQ(captured.status().code(), absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace ngf::bridges
