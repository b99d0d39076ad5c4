#include "ngf/sim/ground_truth.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <set>
#include <string>

#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "sim_test_util.h"
#include "testing/test_paths.h"

namespace ngf::sim {
namespace {

class GroundTruthTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto lib = SharedLibrary();
    auto scene = GenerateScene(*lib, 100, 0);
    ASSERT_TRUE(scene.ok());
    auto world = SimWorld::Create(lib, *scene);
    ASSERT_TRUE(world.ok());
    world_ = *world;
    config_.cache_dir = testing::MakeTempDir();
    config_.label_params.max_points = 30;
    auto gt = SceneGroundTruth::Build(*world_, config_);
    ASSERT_TRUE(gt.ok()) << gt.status();
    gt_ = *gt;
  }
  static void TearDownTestSuite() {
    gt_.reset();
    world_.reset();
  }
  static std::shared_ptr<const SimWorld> world_;
  static std::shared_ptr<const SceneGroundTruth> gt_;
  static GroundTruthConfig config_;
};
std::shared_ptr<const SimWorld> GroundTruthTest::world_;
std::shared_ptr<const SceneGroundTruth> GroundTruthTest::gt_;
GroundTruthConfig GroundTruthTest::config_;

// Sets an environment variable for one scope (nullptr: unset) and restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    value ? setenv(name, value, 1) : unsetenv(name);
  }
  ~ScopedEnv() { old_ ? setenv(name_, old_->c_str(), 1) : unsetenv(name_); }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

// The cache never lands in the working folder: a relative or empty $XDG_CACHE_HOME / $HOME is
// skipped (it used to give ./.ngf_cache).
TEST(DefaultCacheDirTest, OnlyAbsoluteFoldersCount) {
  {
    ScopedEnv ngf("NGF_CACHE_DIR", "/srv/ngf-cache");
    EXPECT_EQ(DefaultCacheDir(), "/srv/ngf-cache");
  }
  ScopedEnv ngf("NGF_CACHE_DIR", nullptr);
  {
    ScopedEnv xdg("XDG_CACHE_HOME", "/var/cache/u");
    EXPECT_EQ(DefaultCacheDir(), "/var/cache/u/ngf");
  }
  ScopedEnv xdg("XDG_CACHE_HOME", "relative");
  {
    ScopedEnv home("HOME", "/home/robot");
    EXPECT_EQ(DefaultCacheDir(), "/home/robot/.cache/ngf");
  }
  for (const char* home_value : {"", "relative/home"}) {
    ScopedEnv home("HOME", home_value);
    const std::string dir = DefaultCacheDir();  // the passwd home, or none
    if (!dir.empty()) {
      EXPECT_EQ(dir.front(), '/') << dir;
      EXPECT_NE(dir.find("/.cache/ngf"), std::string::npos) << dir;
    }
  }
}

TEST_F(GroundTruthTest, PointAndViewGraspnessAreShares) {
  ASSERT_EQ(gt_->num_objects(), world_->scene().objects.size());
  double total = 0;
  for (size_t i = 0; i < gt_->num_objects(); ++i) {
    for (float g : gt_->point_graspness(i)) {
      ASSERT_GE(g, 0.0f);
      ASSERT_LE(g, 1.0f);
      total += g;
    }
    const auto views = gt_->ViewGraspness(i, 0);
    ASSERT_EQ(views.size(), 300u);
    for (float v : views) {
      ASSERT_GE(v, 0.0f);
      ASSERT_LE(v, 1.0f);
    }
  }
  EXPECT_GT(total, 0.0);
}

TEST_F(GroundTruthTest, CachedRebuildIsIdentical) {
  auto again = SceneGroundTruth::Build(*world_, config_);
  ASSERT_TRUE(again.ok());
  for (size_t i = 0; i < gt_->num_objects(); ++i) {
    EXPECT_EQ((*again)->point_graspness(i), gt_->point_graspness(i));
  }
}

TEST_F(GroundTruthTest, PixelGraspnessFollowsNearestLabelPoint) {
  auto space = PerceptionSpace::Create();
  SensorConfig sc;
  sc.intrinsics = *CameraIntrinsics::RealSenseD435().Downsampled(4);
  sc.noise = false;
  auto frame = RgbdSensor(sc).Render(*world_, space->pose(128), 128);
  ASSERT_TRUE(frame.ok());
  auto px = gt_->RenderPixelGraspness(*frame);
  ASSERT_TRUE(px.ok()) << px.status();
  float lo = 1, hi = 0;
  size_t object_px = 0, masked_objects = 0;
  for (int v = 0; v < frame->depth_m.height(); ++v) {
    for (int u = 0; u < frame->depth_m.width(); ++u) {
      const bool masked = px->mask.at(u, v) != 0;
      if (frame->label.at(u, v) > 0) {
        ++object_px;
        masked_objects += masked;
      }
      if (!masked) {
        EXPECT_EQ(px->raw.at(u, v), 0.0f);
        continue;
      }
      lo = std::min(lo, px->normalized.at(u, v));
      hi = std::max(hi, px->normalized.at(u, v));
      // Raw value = graspness of the nearest label point (recomputed here).
      const Vec3f p = (frame->T_W_C * frame->intrinsics.Backproject(u, v, frame->depth_m.at(u, v)))
                          .cast<float>();
      const int64_t nn = gt_->label_points_W().Nearest(p);
      ASSERT_GE(nn, 0);
      EXPECT_EQ(px->raw.at(u, v), gt_->label_graspness(nn));
    }
  }
  EXPECT_EQ(masked_objects, object_px);
  EXPECT_FLOAT_EQ(lo, 0.0f);
  EXPECT_FLOAT_EQ(hi, 1.0f);
  // A frame of the wrong size is rejected.
  RgbdFrame bad = *frame;
  bad.depth_m = DepthImage(10, 10, 1, 0.5f);
  EXPECT_FALSE(gt_->RenderPixelGraspness(bad).ok());
}

TEST_F(GroundTruthTest, GroundTruthGraspsAreFeasibleAndPosed) {
  const grasp::GraspGroup g = gt_->GroundTruthGrasps(0.8, 50);
  ASSERT_GT(g.size(), 0u);
  std::set<int> ids;
  for (const auto& o : world_->scene().objects) ids.insert(o.object_id);
  double prev = 2.0;
  for (const grasp::Grasp& x : g) {
    EXPECT_TRUE(ids.count(x.object_id));
    EXPECT_GE(x.score, 1.1 - 0.8 - 1e-9);
    EXPECT_LE(x.score, 1.0 + 1e-9);
    EXPECT_LE(x.score, prev + 1e-12);
    prev = x.score;
    EXPECT_LE(x.width, 0.1 + 1e-9);
    EXPECT_NEAR(x.R.determinant(), 1.0, 1e-6);
    EXPECT_GT(x.t.z(), -1e-3);  // on the objects, above the table
  }
}

}  // namespace
}  // namespace ngf::sim
