// Drives `ngf eval` (RunEvalCommand) in-process.
#include <gtest/gtest.h>

#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "engine/eval/eval_test_util.h"
#include "ngf/eval/evaluator.h"
#include "ngf/io/json.h"
#include "ngf/sim/graspnet_export.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "testing/cli_runner.h"

namespace ngf::cli {
int RunEvalCommand(int argc, char** argv);
}  // namespace ngf::cli

namespace ngf::eval {
namespace {

using RunResult = ::ngf::testing::CliResult;

RunResult RunEval(std::vector<std::string> words) {
  words.insert(words.begin(), "eval");
  return ::ngf::testing::RunCli(cli::RunEvalCommand, std::move(words));
}

class EvalCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = testing::SharedWorld();
    ASSERT_NE(world_, nullptr);
    auto scene = EvalScene::FromSimWorld(*world_);
    ASSERT_TRUE(scene.ok()) << scene.status();
    grasps_W_ = testing::RandomGraspsNearObjects(*scene, 120, 77);
    dir_ = ngf::testing::MakeTempDir();
    grasps_path_ = dir_ + "/grasps_W.npy";
    ASSERT_TRUE(grasp::WriteGraspNpy(grasps_path_, grasps_W_).ok());
    auto direct = EvaluateGrasps(*scene, grasps_W_);
    ASSERT_TRUE(direct.ok());
    direct_ap_ = direct->ap;
  }
  std::vector<std::string> SimArgs() const {
    return {"--grasps",  grasps_path_,
            "--scene",   std::to_string(world_->scene().scene_id),
            "--objects", ngf::testing::ObjectsDir()};
  }

  std::shared_ptr<const sim::SimWorld> world_;
  grasp::GraspGroup grasps_W_;
  std::string dir_, grasps_path_;
  double direct_ap_ = 0;
};

TEST_F(EvalCommandTest, SimSceneJsonMatchesLibrary) {
  std::vector<std::string> args = SimArgs();
  args.push_back("--json");
  const RunResult r = RunEval(args);
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = io::Json::Parse(r.out);
  ASSERT_TRUE(j.ok()) << j.status() << "\n" << r.out;
  EXPECT_DOUBLE_EQ(*j->GetNumber("ap"), direct_ap_);
  EXPECT_EQ(*j->Find("counts")->GetNumber("input"), 120);
  EXPECT_EQ(*j->GetString("frame"), "world");
  EXPECT_EQ(*j->GetNumber("max_grasps_per_object"), 10);

  args.insert(args.end(), {"--per-object", "5"});
  const RunResult five = RunEval(args);
  ASSERT_EQ(five.code, 0) << five.err;
  auto j5 = io::Json::Parse(five.out);
  ASSERT_TRUE(j5.ok());
  EXPECT_LE(*j5->Find("counts")->GetNumber("evaluated"), 5.0 * world_->scene().objects.size());
}

TEST_F(EvalCommandTest, TextSummary) {
  const RunResult r = RunEval(SimArgs());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("AP0.8"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("after NMS"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("top grasps"), std::string::npos) << r.out;
}

TEST_F(EvalCommandTest, ErrorsNameTheFlag) {
  RunResult r = RunEval({"--scene", "100"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--grasps"), std::string::npos) << r.err;

  std::vector<std::string> args = SimArgs();
  args.insert(args.end(), {"--frame", "table"});
  r = RunEval(args);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--frame"), std::string::npos) << r.err;

  args = SimArgs();
  args.insert(args.end(), {"--per-object", "0"});
  r = RunEval(args);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--per-object"), std::string::npos) << r.err;

  args = SimArgs();
  args.insert(args.end(), {"--bogus", "1"});
  r = RunEval(args);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bogus"), std::string::npos) << r.err;

  r = RunEval({"--grasps", dir_ + "/missing.npy", "--scene", "100"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("missing.npy"), std::string::npos) << r.err;

  // A NaN row is reported with its index.
  grasp::GraspGroup bad = grasps_W_;
  bad[4].t.x() = std::numeric_limits<double>::quiet_NaN();
  const std::string bad_path = dir_ + "/bad.npy";
  ASSERT_TRUE(grasp::WriteGraspNpy(bad_path, bad).ok());
  args = SimArgs();
  args[1] = bad_path;
  r = RunEval(args);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("row 4"), std::string::npos) << r.err;
  // --lenient skips it, as graspnetAPI does, and says so.
  args.push_back("--lenient");
  r = RunEval(args);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("lenient: 1 rows skipped"), std::string::npos) << r.out;

  r = RunEval({"--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--graspnet-root"), std::string::npos);
}

TEST_F(EvalCommandTest, GraspNetFolderWithCameraFrameGrasps) {
  auto space = sim::PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  sim::SensorConfig sensor_config;
  sensor_config.intrinsics = *CameraIntrinsics::RealSenseD435().Downsampled(4);
  const std::string root = dir_ + "/graspnet";
  const int view = 30;
  ASSERT_TRUE(
      sim::ExportGraspNetScene(*world_, *space, sim::RgbdSensor(sensor_config), root, {view}).ok());
  // A graspnetAPI-style dump: grasps in the view's camera frame.
  const std::string cam_path = dir_ + "/grasps_C.npy";
  ASSERT_TRUE(
      grasp::WriteGraspNpy(cam_path, grasps_W_.Transformed(space->pose(view).inverse())).ok());
  const std::string scene_id = std::to_string(world_->scene().scene_id);
  const RunResult folder =
      RunEval({"--grasps", cam_path, "--graspnet-root", root, "--scene", scene_id, "--view",
               std::to_string(view), "--objects", ngf::testing::ObjectsDir(), "--json"});
  ASSERT_EQ(folder.code, 0) << folder.err;
  auto jf = io::Json::Parse(folder.out);
  ASSERT_TRUE(jf.ok()) << jf.status();
  EXPECT_EQ(*jf->GetString("frame"), "camera");
  // The per-grasp records are in the input's (camera) frame, not the table's: the view's camera
  // is far from the table origin, so the two differ by decimetres.
  const grasp::GraspGroup in_camera = grasps_W_.Transformed(space->pose(view).inverse());
  auto records = jf->GetArray("grasps");
  ASSERT_TRUE(records.ok() && !(*records)->empty());
  for (const io::Json& rec : **records) {
    const size_t input = static_cast<size_t>(*rec.GetNumber("input_index"));
    const auto* tt = &rec.Find("t")->as_array();
    ASSERT_EQ(tt->size(), 3u);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR((*tt)[a].as_number(), in_camera[input].t[a], 1e-6);
    EXPECT_GT((in_camera[input].t - grasps_W_[input].t).norm(), 0.1);
    EXPECT_NEAR(rec.Find("R")->as_array()[0].as_number(), in_camera[input].R(0, 0), 1e-6);
  }
  // The same camera-frame dump on the simulated scene (crop in camera axes too).
  std::vector<std::string> args = SimArgs();
  args[1] = cam_path;
  args.insert(args.end(), {"--frame", "camera", "--view", std::to_string(view), "--json"});
  const RunResult sim = RunEval(args);
  ASSERT_EQ(sim.code, 0) << sim.err;
  auto js = io::Json::Parse(sim.out);
  ASSERT_TRUE(js.ok());
  EXPECT_DOUBLE_EQ(*jf->GetNumber("ap"), *js->GetNumber("ap"));
  EXPECT_EQ(*jf->Find("counts")->GetNumber("evaluated"),
            *js->Find("counts")->GetNumber("evaluated"));
  // Every view has its annotation (evaluation needs no images), so view 31 evaluates; a view
  // outside the perception space is an error.
  const RunResult other =
      RunEval({"--grasps", cam_path, "--graspnet-root", root, "--scene", scene_id, "--view", "31",
               "--objects", ngf::testing::ObjectsDir()});
  EXPECT_EQ(other.code, 0) << other.err;
  const RunResult missing =
      RunEval({"--grasps", cam_path, "--graspnet-root", root, "--scene", scene_id, "--view", "256",
               "--objects", ngf::testing::ObjectsDir()});
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.err.find("256"), std::string::npos) << missing.err;
}

TEST_F(EvalCommandTest, ContactsFlagSelectsTheGraspnetModel) {
  std::vector<std::string> args = SimArgs();
  args.insert(args.end(), {"--contacts", "graspnet", "--json"});
  const RunResult r = RunEval(args);
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = io::Json::Parse(r.out);
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_EQ(*j->GetString("contacts"), "graspnet");
  // The same as the engine's evaluation with SDFs computed from the library meshes.
  EvalSceneOptions options;
  options.sdf_loader = ComputedSdfLoader();
  auto scene = EvalScene::FromSimWorld(*world_, options);
  ASSERT_TRUE(scene.ok()) << scene.status();
  EvalConfig config;
  config.contacts = ContactModel::kGraspNet;
  auto direct = EvaluateGrasps(*scene, grasps_W_, config);
  ASSERT_TRUE(direct.ok());
  EXPECT_DOUBLE_EQ(*j->GetNumber("ap"), direct->ap);

  args = SimArgs();
  args.insert(args.end(), {"--contacts", "sdf"});
  const RunResult bad = RunEval(args);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--contacts"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("'sdf'"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace ngf::eval
