#include "ngf/bridges/replay_camera.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "ngf/io/graspnet_scene.h"
#include "testing/test_paths.h"

namespace ngf::bridges {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr int kSceneId = 7;

io::GraspNetSceneMeta MakeMeta(const std::string& camera) {
  io::GraspNetSceneMeta meta;
  meta.scene_id = kSceneId;
  meta.camera = camera;
  meta.intrinsics = CameraIntrinsics{40, 30, 35.5, 36.25, 19.75, 14.5};
  std::vector<SE3> T_W_C;
  for (int i = 0; i < 3; ++i) {
    const double a = 0.5 * i;
    T_W_C.push_back(LookAt(Vec3d(0.4 * std::cos(a), 0.4 * std::sin(a), 0.45), Vec3d::Zero()));
  }
  meta.cam0_wrt_table = T_W_C[0];
  for (const SE3& p : T_W_C) meta.camera_poses.push_back(T_W_C[0].inverse() * p);
  meta.object_ids = {2, 5};
  return meta;
}

io::GraspNetView MakeView(const io::GraspNetSceneMeta& meta, int seed) {
  const int w = meta.intrinsics.width, h = meta.intrinsics.height;
  io::GraspNetView view;
  view.rgb = ColorImage(w, h, 3);
  view.depth_m = DepthImage(w, h, 1);
  view.label = LabelImage(w, h, 1);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      for (int c = 0; c < 3; ++c) view.rgb.at(u, v, c) = static_cast<uint8_t>(5 * u + v * c + seed);
      // Whole millimetres: the PNG round trip is exact. Some pixels invalid.
      view.depth_m.at(u, v) =
          (u + 2 * v + seed) % 9 == 0 ? 0.0f : static_cast<float>(350 + u + 7 * v + seed) / 1000.0f;
      view.label.at(u, v) = static_cast<uint8_t>((u / 8 + seed) % 3);
    }
  }
  for (int id : meta.object_ids) {
    io::GraspNetObjectPose o;
    o.object_id = id;
    o.name = "obj_" + std::to_string(id);
    o.T_C_O = SE3::Translation(Vec3d(0.01 * id, -0.02, 0.4 + 0.01 * seed));
    view.objects.push_back(o);
  }
  return view;
}

class ReplayCameraTest : public ::testing::Test {
 protected:
  // Writes the scene with the views `ann_ids` recorded; returns the views written.
  std::vector<io::GraspNetView> Write(const std::vector<int>& ann_ids,
                                      const std::string& camera = "realsense") {
    meta_ = MakeMeta(camera);
    auto writer = io::GraspNetSceneWriter::Create(root_, meta_);
    EXPECT_TRUE(writer.ok()) << writer.status();
    std::vector<io::GraspNetView> views(meta_.num_views());
    for (int id : ann_ids) {
      views[id] = MakeView(meta_, id);
      EXPECT_TRUE(writer->WriteView(id, views[id]).ok());
    }
    return views;
  }

  void ExpectFrameIsView(const CapturedFrame& c, const io::GraspNetView& view, int ann_id) {
    EXPECT_TRUE(c.has_pose);
    EXPECT_EQ(c.frame.intrinsics, meta_.intrinsics);
    EXPECT_LT(c.frame.T_W_C.MaxAbsDiff(meta_.T_W_C(ann_id)), 1e-12) << "view " << ann_id;
    EXPECT_TRUE(c.frame.depth_m == view.depth_m) << "view " << ann_id;
    EXPECT_TRUE(c.frame.rgb == view.rgb) << "view " << ann_id;
    EXPECT_TRUE(c.frame.label == view.label) << "view " << ann_id;
  }

  std::string root_ = testing::MakeTempDir();
  io::GraspNetSceneMeta meta_;
};

TEST_F(ReplayCameraTest, ReplaysEveryRecordedViewWithItsOwnPoseThenRunsOut) {
  const std::vector<io::GraspNetView> views = Write({0, 1, 2});
  auto camera = ReplayCamera::Open(root_, kSceneId);
  ASSERT_TRUE(camera.ok()) << camera.status();
  EXPECT_EQ((*camera)->kind(), "replay");
  EXPECT_THAT((*camera)->views(), ElementsAre(0, 1, 2));
  const SE3 ignored = SE3::Translation(Vec3d(9, 9, 9));
  for (int id = 0; id < 3; ++id) {
    auto c = (*camera)->Capture(ignored);
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectFrameIsView(*c, views[id], id);
    EXPECT_GT(c->frame.T_W_C.MaxAbsDiff(ignored), 1.0) << "the loop's pose must be ignored";
  }
  EXPECT_EQ((*camera)->remaining(), 0);
  for (int again = 0; again < 2; ++again) {
    auto end = (*camera)->Capture(ignored);
    EXPECT_EQ(end.status().code(), absl::StatusCode::kOutOfRange);
    EXPECT_THAT(end.status().message(), HasSubstr("all 3 views were replayed"));
  }
}

TEST_F(ReplayCameraTest, ReplaysTheChosenViewsInTheirOrder) {
  const std::vector<io::GraspNetView> views = Write({0, 1, 2});
  auto camera = ReplayCamera::Open(root_, kSceneId, "realsense", {2, 0});
  ASSERT_TRUE(camera.ok()) << camera.status();
  for (int id : {2, 0}) {
    auto c = (*camera)->Capture(SE3());
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectFrameIsView(*c, views[id], id);
  }
  auto end = (*camera)->Capture(SE3());
  EXPECT_EQ(end.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(end.status().message(), HasSubstr("all 2 views"));
}

TEST_F(ReplayCameraTest, AllViewsMeansTheRecordedOnes) {
  const std::vector<io::GraspNetView> views = Write({0, 2});
  auto camera = ReplayCamera::Open(root_, kSceneId);
  ASSERT_TRUE(camera.ok()) << camera.status();
  EXPECT_THAT((*camera)->views(), ElementsAre(0, 2));
  auto c = (*camera)->Capture(SE3());
  ASSERT_TRUE(c.ok());
  ExpectFrameIsView(*c, views[0], 0);
  c = (*camera)->Capture(SE3());
  ASSERT_TRUE(c.ok());
  ExpectFrameIsView(*c, views[2], 2);
}

TEST_F(ReplayCameraTest, AnUnrecordedViewIsNotFound) {
  Write({0, 2});
  for (int id : {1, 3, -1}) {
    auto camera = ReplayCamera::Open(root_, kSceneId, "realsense", {0, id});
    EXPECT_EQ(camera.status().code(), absl::StatusCode::kNotFound) << id;
    EXPECT_THAT(camera.status().message(), HasSubstr("view " + std::to_string(id)));
  }
}

TEST_F(ReplayCameraTest, ASceneWithoutRecordedViewsIsNotFound) {
  Write({});
  auto camera = ReplayCamera::Open(root_, kSceneId);
  EXPECT_EQ(camera.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(camera.status().message(), HasSubstr("no recorded views"));
}

TEST_F(ReplayCameraTest, AMissingFolderIsAnErrorNamingThePath) {
  Write({0});
  const std::string missing = root_ + "/elsewhere";
  auto camera = ReplayCamera::Open(missing, kSceneId);
  EXPECT_EQ(camera.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(camera.status().message(), HasSubstr(missing + "/scenes/scene_0007/realsense"));
  auto other_scene = ReplayCamera::Open(root_, kSceneId + 1);
  EXPECT_THAT(other_scene.status().message(), HasSubstr("scene_0008"));
}

TEST_F(ReplayCameraTest, ReplaysTheKinectFolder) {
  const std::vector<io::GraspNetView> views = Write({1}, "kinect");
  auto camera = ReplayCamera::Open(root_, kSceneId, "kinect");
  ASSERT_TRUE(camera.ok()) << camera.status();
  auto c = (*camera)->Capture(SE3());
  ASSERT_TRUE(c.ok()) << c.status();
  ExpectFrameIsView(*c, views[1], 1);
  EXPECT_FALSE(ReplayCamera::Open(root_, kSceneId, "realsense").ok());
}

TEST_F(ReplayCameraTest, ACorruptViewFailsAndTheNextIsStillReplayed) {
  const std::vector<io::GraspNetView> views = Write({0, 1});
  auto camera = ReplayCamera::Open(root_, kSceneId);
  ASSERT_TRUE(camera.ok()) << camera.status();
  const std::string rgb0 = io::GraspNetCameraDir(root_, kSceneId, "realsense") + "/rgb/0000.png";
  testing::WriteFileBytes(rgb0, "not a png");
  auto bad = (*camera)->Capture(SE3());
  EXPECT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("0000.png"));
  auto good = (*camera)->Capture(SE3());
  ASSERT_TRUE(good.ok()) << good.status();
  ExpectFrameIsView(*good, views[1], 1);
}

}  // namespace
}  // namespace ngf::bridges
