// Drives `ngf detect` (RunDetectCommand) in-process on a tiny mapping budget.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "ngf/cli/commands.h"
#include "ngf/grasp/grasp.h"
#include "ngf/io/ply.h"
#include "ngf/sim/perception_space.h"
#include "testing/cli_runner.h"
#include "testing/test_paths.h"

namespace ngf::cli {
namespace {

using RunResult = ::ngf::testing::CliResult;

RunResult RunDetect(std::vector<std::string> words) {
  words.insert(words.begin(), {"detect", "--objects", ::ngf::testing::ObjectsDir()});
  return ::ngf::testing::RunCli(RunDetectCommand, std::move(words));
}

const std::vector<std::string> kTinyMapping = {
    "--iterations-first", "60", "--iterations", "20", "--rays", "800",
    "--downsample",       "4",  "--no-eval"};

std::vector<std::string> With(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(DetectCommandTest, MapsDetectsAndWritesGraspsInBothFrames) {
  const std::string dir = ::ngf::testing::MakeTempDir();
  const RunResult r = RunDetect(With(
      {"--walk", "0:1", "--graspness", "onnx", "--threshold", "0", "--seeds", "64", "--out", dir},
      kTinyMapping));
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("graspness onnx"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("64 seeds"), std::string::npos) << r.out;
  auto grasps = grasp::ReadGraspNpy(dir + "/grasps.npy");
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  ASSERT_GT(grasps->size(), 0u) << r.out;
  auto ply = io::ReadPly(dir + "/grasps.ply");
  ASSERT_TRUE(ply.ok()) << ply.status();
  EXPECT_TRUE(std::filesystem::exists(dir + "/mesh_graspness.ply"));
  // The same grasps in the camera frame of view 0: T_C_W applied.
  const std::string cam = dir + "/camera";
  const RunResult rc =
      RunDetect(With({"--walk", "0:1", "--graspness", "onnx", "--threshold", "0", "--seeds", "64",
                      "--frame", "camera", "--camera-view", "0", "--out", cam},
                     kTinyMapping));
  ASSERT_EQ(rc.code, 0) << rc.err;
  auto in_camera = grasp::ReadGraspNpy(cam + "/grasps.npy");
  ASSERT_TRUE(in_camera.ok()) << in_camera.status();
  ASSERT_EQ(in_camera->size(), grasps->size());  // mapping and detection are deterministic
  auto space = sim::PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  const grasp::GraspGroup back = in_camera->Transformed(space->pose(0));
  EXPECT_LT((back[0].t - (*grasps)[0].t).norm(), 1e-6);
}

// A GraspNet-1Billion folder (here one ngf exports) as input: its RealSense views with their
// camera poses, scored against its annotations.
TEST(DetectCommandTest, RunsOnAGraspNetFolder) {
  const std::string dir = ::ngf::testing::MakeTempDir();
  const std::string root = dir + "/graspnet";
  const RunResult exported = ::ngf::testing::RunCli(
      RunSimCommand, {"sim", "export-graspnet", "--objects", ::ngf::testing::ObjectsDir(),
                      "--scene", "100", "--views", "0,1", "--downsample", "4", "--root", root});
  ASSERT_EQ(exported.code, 0) << exported.err;
  const RunResult r = RunDetect({"--graspnet",
                                 root,
                                 "--scene",
                                 "100",
                                 "--views",
                                 "0,1",
                                 "--downsample",
                                 "1",
                                 "--graspness",
                                 "geometric",
                                 "--iterations-first",
                                 "60",
                                 "--iterations",
                                 "20",
                                 "--rays",
                                 "800",
                                 "--threshold",
                                 "0",
                                 "--seeds",
                                 "64",
                                 "--eval",
                                 "--camera-view",
                                 "1",
                                 "--frame",
                                 "camera",
                                 "--out",
                                 dir});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("GraspNet scene 100"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("graspnetAPI"), std::string::npos) << r.out;  // the score line
  auto grasps = grasp::ReadGraspNpy(dir + "/grasps.npy");
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  // A view the folder does not have is named.
  const RunResult missing = RunDetect({"--graspnet", root, "--scene", "100", "--views", "7",
                                       "--graspness", "geometric", "--out", dir});
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.err.find("0007"), std::string::npos) << missing.err;
}

TEST(DetectCommandTest, BadFlagsAndFilesAreNamed) {
  const std::string dir = ::ngf::testing::MakeTempDir();
  RunResult r = RunDetect({"--frame", "gripper", "--views", "0", "--out", dir});
  EXPECT_EQ(r.code, 2) << r.err;
  r = RunDetect(
      With({"--views", "0", "--frame", "sideways", "--graspness", "geometric", "--out", dir},
           kTinyMapping));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--frame"), std::string::npos) << r.err;
  r = RunDetect({"--views", "0", "--graspness-model", dir + "/missing.onnx", "--out", dir});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(dir + "/missing.onnx"), std::string::npos) << r.err;
  r = RunDetect({"--views", "0", "--graspness-runtime", "tensorrt", "--out", dir});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--graspness-runtime must be auto or opencv, got 'tensorrt'"),
            std::string::npos)
      << r.err;
  r = RunDetect(
      {"--views", "0", "--graspness", "geometric", "--graspness-runtime", "opencv", "--out", dir});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--graspness-runtime is for --graspness onnx"), std::string::npos) << r.err;
  r = RunDetect({"--load", dir + "/missing.ngfscene", "--out", dir});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("missing.ngfscene"), std::string::npos) << r.err;
  r = RunDetect({"--views", "0", "--cone", "120", "--out", dir});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--cone"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace ngf::cli
