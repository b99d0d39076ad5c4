#include "ngf/sim/rgbd_sensor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ngf/reference/ray_casts.h"
#include "ngf/sim/perception_space.h"
#include "sim_test_util.h"

namespace ngf::sim {
namespace {

std::shared_ptr<const SimWorld> MakeWorld(int scene_id) {
  auto lib = SharedLibrary();
  auto scene = GenerateScene(*lib, scene_id, 0);
  EXPECT_TRUE(scene.ok()) << scene.status();
  auto world = SimWorld::Create(lib, *scene);
  EXPECT_TRUE(world.ok()) << world.status();
  return *world;
}

std::shared_ptr<const SimWorld> EmptyTable() {
  auto world = SimWorld::Create(SharedLibrary(), SimScene{});
  EXPECT_TRUE(world.ok());
  return *world;
}

SensorConfig Config(bool noise, int downsample = 2) {
  SensorConfig c;
  c.intrinsics = *CameraIntrinsics::RealSenseD435().Downsampled(downsample);
  c.noise = noise;
  return c;
}

TEST(RgbdSensorTest, NoiseFreeDepthEqualsRayCastDepth) {
  auto world = MakeWorld(100);
  auto space = PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  const RgbdSensor sensor(Config(false));
  for (int view : {0, 100, 255}) {
    auto frame = sensor.Render(*world, space->pose(view), view);
    ASSERT_TRUE(frame.ok()) << frame.status();
    ASSERT_TRUE(frame->Validate().ok());
    geometry::RayHits ref;
    reference::CastCameraReference(world->ray_scene(), sensor.config().intrinsics,
                                   space->pose(view), &ref);
    int objects = 0;
    for (int v = 0; v < frame->depth_m.height(); ++v) {
      for (int u = 0; u < frame->depth_m.width(); ++u) {
        const size_t i = static_cast<size_t>(v) * frame->depth_m.width() + u;
        const float expect = ref.hit(i) ? ref.t[i] : 0.0f;
        ASSERT_NEAR(frame->depth_m.at(u, v), expect, 1e-5f) << "pixel " << u << "," << v;
        const uint32_t label = ref.hit(i) ? ref.geometry_id[i] : 0;
        ASSERT_EQ(frame->label.at(u, v), label);
        objects += label > 0;
      }
    }
    EXPECT_GT(objects, 1000) << "objects should be visible from view " << view;
  }
}

TEST(RgbdSensorTest, AxialNoiseMatchesModelAndIsSeeded) {
  auto world = EmptyTable();
  const SE3 top_down = LookAt(Vec3d(0.01, 0.0, 0.6), Vec3d(0, 0, 0), Vec3d::UnitX());
  const RgbdSensor clean_sensor(Config(false));
  const RgbdSensor noisy_sensor(Config(true));
  auto clean = clean_sensor.Render(*world, top_down, 3);
  auto noisy = noisy_sensor.Render(*world, top_down, 3);
  auto again = noisy_sensor.Render(*world, top_down, 3);
  auto other = noisy_sensor.Render(*world, top_down, 4);
  ASSERT_TRUE(clean.ok() && noisy.ok() && again.ok() && other.ok());
  EXPECT_TRUE(noisy->depth_m == again->depth_m);
  EXPECT_FALSE(noisy->depth_m == other->depth_m);
  const SensorNoiseModel nm;
  double sum = 0, sum2 = 0;
  size_t valid = 0, dropped = 0, total = 0;
  for (size_t i = 0; i < clean->depth_m.num_pixels(); ++i) {
    const float z = clean->depth_m.data()[i];
    if (z <= 0) continue;
    ++total;
    const float zn = noisy->depth_m.data()[i];
    if (zn <= 0) {
      ++dropped;
      continue;
    }
    const double sigma = nm.axial_base_m + nm.axial_quadratic_per_m * z * z;
    const double r = (zn - z) / sigma;
    sum += r;
    sum2 += r * r;
    ++valid;
  }
  ASSERT_GT(valid, 100000u);
  const double mean = sum / valid;
  const double stddev = std::sqrt(sum2 / valid - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.02);
  EXPECT_NEAR(stddev, 1.0, 0.03);
  // A flat, frontal table has no edges or grazing pixels: only speckle dropout.
  EXPECT_NEAR(static_cast<double>(dropped) / total, nm.random_dropout_probability, 0.001);
}

TEST(RgbdSensorTest, GrazingAndEdgePixelsAreDropped) {
  auto world = MakeWorld(100);
  // A low camera sees the table at grazing angles far away.
  const SE3 low = LookAt(Vec3d(0.6, 0.0, 0.12), Vec3d(0, 0, 0.02));
  const RgbdSensor noisy(Config(true));
  auto frame = noisy.Render(*world, low, 1);
  ASSERT_TRUE(frame.ok());
  geometry::RayHits hits;
  ASSERT_TRUE(noisy.RenderHits(*world, low, &hits).ok());
  const CameraIntrinsics& K = noisy.config().intrinsics;
  size_t grazing = 0, grazing_valid = 0;
  size_t edge = 0, edge_valid = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const size_t i = static_cast<size_t>(v) * K.width + u;
      if (!hits.hit(i)) continue;
      const Vec3f d = (low.R().cast<float>() * K.RayDirection(u, v).cast<float>()).normalized();
      const float cosang = std::abs(hits.normal[i].dot(d));
      const bool valid = frame->depth_m.at(u, v) > 0;
      if (cosang < std::cos(75.0 * M_PI / 180.0)) {
        ++grazing;
        grazing_valid += valid;
        continue;
      }
      bool is_edge = false;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= K.width || vv >= K.height) continue;
          const size_t j = static_cast<size_t>(vv) * K.width + uu;
          if (hits.hit(j) && hits.t[j] < hits.t[i] - 0.015f) is_edge = true;
        }
      }
      if (is_edge) {
        ++edge;
        edge_valid += valid;
      }
    }
  }
  ASSERT_GT(grazing, 1000u);
  EXPECT_EQ(grazing_valid, 0u);
  ASSERT_GT(edge, 200u);
  const double kept = static_cast<double>(edge_valid) / edge;
  EXPECT_NEAR(kept, 0.5, 0.1);
}

TEST(RgbdSensorTest, ColourShowsObjectsAndTable) {
  auto world = MakeWorld(100);
  auto space = PerceptionSpace::Create();
  const RgbdSensor sensor(Config(true, 4));
  auto frame = sensor.Render(*world, space->pose(128), 128);
  ASSERT_TRUE(frame.ok());
  EXPECT_EQ(frame->rgb.width(), 320);
  EXPECT_EQ(frame->rgb.height(), 180);
  double table_mean = 0;
  int table_n = 0;
  for (int v = 0; v < frame->rgb.height(); ++v) {
    for (int u = 0; u < frame->rgb.width(); ++u) {
      if (frame->label.at(u, v) == 0 && frame->depth_m.at(u, v) > 0) {
        table_mean += frame->rgb.at(u, v, 0);
        ++table_n;
      }
    }
  }
  ASSERT_GT(table_n, 0);
  table_mean /= table_n;
  EXPECT_GT(table_mean, 60);
  EXPECT_LT(table_mean, 250);
}

TEST(RgbdSensorTest, RejectsNonRigidPoseAndBadIntrinsics) {
  auto world = EmptyTable();
  const RgbdSensor sensor(Config(true));
  SE3 bad = SE3::Identity();
  bad.R()(0, 0) = 2.0;
  auto frame = sensor.Render(*world, bad);
  ASSERT_FALSE(frame.ok());
  EXPECT_NE(frame.status().message().find("T_W_C"), std::string::npos) << frame.status();
  SensorConfig c;
  c.intrinsics.fx = 0;
  auto bad_k = RgbdSensor(c).Render(*world, SE3::Identity());
  ASSERT_FALSE(bad_k.ok());
  EXPECT_NE(bad_k.status().message().find("fx"), std::string::npos);
}

}  // namespace
}  // namespace ngf::sim
