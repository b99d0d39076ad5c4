#include "ngf/sim/graspness_dataset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "ngf/graspness/model_input.h"
#include "ngf/io/npy.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/scene_generator.h"
#include "sim_test_util.h"
#include "testing/test_paths.h"

namespace ngf::sim {
namespace {

TEST(GraspnessDatasetTest, ViewsAreDistinctSortedAndShiftedByScene) {
  const std::vector<int> a = DatasetViews(0, 16, 256), b = DatasetViews(5, 16, 256);
  ASSERT_EQ(a.size(), 16u);
  ASSERT_EQ(b.size(), 16u);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(std::set<int>(a.begin(), a.end()).size(), 16u);
  EXPECT_EQ(a[1], 16);
  EXPECT_EQ(b[0], 5);
  EXPECT_EQ(DatasetViews(3, 500, 256).size(), 256u);
  EXPECT_TRUE(DatasetViews(3, 0, 256).empty());
}

// One scene written and read back: the documented shapes, inputs equal to the channels of the
// sensor's own render of each view, targets in [0, 1] and zero off the mask, the done marker.
TEST(GraspnessDatasetTest, WritesTheDocumentedArrays) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  auto scene = GenerateScene(*lib, 100, 0);
  ASSERT_TRUE(scene.ok());
  auto world = SimWorld::Create(lib, *scene);
  ASSERT_TRUE(world.ok());
  GroundTruthConfig config;
  config.cache_dir = testing::MakeTempDir();
  config.label_params.max_points = 30;
  auto truth = SceneGroundTruth::Build(**world, config);
  ASSERT_TRUE(truth.ok()) << truth.status();
  auto space = PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  auto K = CameraIntrinsics::RealSenseD435().Downsampled(16);  // 80x45
  ASSERT_TRUE(K.ok());
  const std::vector<int> views = {0, 100};
  const std::string dir = testing::MakeTempDir() + "/scene_0100";
  EXPECT_FALSE(DatasetSceneComplete(dir));
  ASSERT_TRUE(WriteGraspnessDatasetScene(**world, **truth, *space, views, *K, true, dir).ok());
  EXPECT_TRUE(DatasetSceneComplete(dir));

  const size_t n = 2, h = K->height, w = K->width, plane = h * w;
  auto inputs = io::ReadNpy(dir + "/inputs.npy");
  ASSERT_TRUE(inputs.ok()) << inputs.status();
  ASSERT_TRUE(inputs
                  ->Expect(io::NpyDtype::kFloat32,
                           {2, graspness::kGraspnessInputChannels, static_cast<int64_t>(h),
                            static_cast<int64_t>(w)},
                           "inputs")
                  .ok());
  SensorConfig sensor_config;
  sensor_config.intrinsics = *K;
  const RgbdSensor sensor(sensor_config);
  const std::vector<double> in = inputs->ToDouble();
  for (size_t k = 0; k < n; ++k) {
    auto frame = sensor.Render(**world, space->pose(views[k]), static_cast<uint64_t>(views[k]));
    ASSERT_TRUE(frame.ok());
    auto expected = graspness::PrepareGraspnessInput(*frame);
    ASSERT_TRUE(expected.ok());
    for (size_t i = 0; i < expected->size(); ++i) {
      ASSERT_EQ(static_cast<float>(in[k * expected->size() + i]), (*expected)[i]) << k << " " << i;
    }
  }
  auto g = io::ReadNpy(dir + "/graspness.npy");
  auto raw = io::ReadNpy(dir + "/graspness_raw.npy");
  auto mask = io::ReadNpy(dir + "/mask.npy");
  ASSERT_TRUE(g.ok() && raw.ok() && mask.ok());
  const std::vector<int64_t> image_shape = {2, static_cast<int64_t>(h), static_cast<int64_t>(w)};
  EXPECT_TRUE(g->Expect(io::NpyDtype::kFloat32, image_shape, "g").ok());
  EXPECT_TRUE(mask->Expect(io::NpyDtype::kUint8, image_shape, "mask").ok());
  const std::vector<double> gv = g->ToDouble(), rv = raw->ToDouble(), mv = mask->ToDouble();
  size_t on_mask = 0;
  for (size_t i = 0; i < n * plane; ++i) {
    ASSERT_TRUE(mv[i] == 0 || mv[i] == 1);
    ASSERT_GE(gv[i], 0);
    ASSERT_LE(gv[i], 1);
    if (mv[i] == 0) {
      ASSERT_EQ(gv[i], 0);
      ASSERT_EQ(rv[i], 0);
    }
    on_mask += mv[i] == 1;
  }
  EXPECT_GT(on_mask, plane / 20);  // the objects are in view
  auto vv = io::ReadNpy(dir + "/views.npy");
  ASSERT_TRUE(vv.ok());
  EXPECT_EQ(vv->ToDouble(), (std::vector<double>{0, 100}));
  auto poses = io::ReadNpy(dir + "/T_W_C.npy");
  ASSERT_TRUE(poses.ok());
  EXPECT_TRUE(poses->Expect(io::NpyDtype::kFloat64, {2, 4, 4}, "poses").ok());
  EXPECT_EQ(poses->ToDouble()[16 + 3], space->pose(100).t().x());
  // A view outside the perception space is refused, and nothing is marked complete.
  const std::string bad = testing::MakeTempDir() + "/bad";
  const absl::Status st =
      WriteGraspnessDatasetScene(**world, **truth, *space, {0, 256}, *K, true, bad);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("view 256 outside [0, 256)"), std::string::npos) << st;
  EXPECT_FALSE(DatasetSceneComplete(bad));
}

}  // namespace
}  // namespace ngf::sim
