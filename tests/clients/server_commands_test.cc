// ngf scene <verb> --server, ngf serve and ngf active-grasp, driven in-process against a real
// server on loopback.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "ngf/cli/commands.h"
#include "ngf/io/image_io.h"
#include "ngf/server/server.h"
#include "testing/cli_runner.h"
#include "testing/sphere_scene.h"
#include "testing/test_paths.h"

namespace ngf::cli {
namespace {

using ::ngf::testing::RunCli;
using ::testing::HasSubstr;

std::string Csv(const Mat4d& m) {
  std::vector<std::string> v;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) v.push_back(absl::StrCat(m(r, c)));
  }
  return absl::StrJoin(v, ",");
}

class ServerCommandsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server::ServerConfig c;
    c.address = "127.0.0.1:0";
    c.log_requests = false;
    auto s = server::NgfServer::Start(c);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = *std::move(s);
    address_ = absl::StrCat("127.0.0.1:", server_->port());
  }
  ::ngf::testing::CliResult Scene(std::vector<std::string> words) {
    words.insert(words.begin(), "scene");
    words.push_back("--server");
    words.push_back(address_);
    return RunCli(RunSceneCommand, words);
  }
  std::unique_ptr<server::NgfServer> server_;
  std::string address_;
};

TEST_F(ServerCommandsTest, EveryVerbOverTheServer) {
  const std::string dir = ::ngf::testing::MakeTempDir();
  ::ngf::testing::SphereScene sphere;
  const SE3 T_W_C = LookAt(Vec3d(0.25, 0.05, 0.25), Vec3d(0, 0, 0.03));
  const RgbdFrame f = sphere.Render(T_W_C, 8);
  ASSERT_TRUE(io::WriteDepthPng(dir + "/depth.png", f.depth_m).ok());
  ASSERT_TRUE(io::WriteColorPng(dir + "/color.png", f.rgb).ok());
  const std::string K =
      absl::StrCat(f.intrinsics.width, ",", f.intrinsics.height, ",", f.intrinsics.fx, ",",
                   f.intrinsics.fy, ",", f.intrinsics.cx, ",", f.intrinsics.cy);
  auto r = Scene({"create", "table", "--bounds", "-0.15,-0.15,-0.01,0.15,0.15,0.15", "--graspness",
                  "geometric", "--intrinsics", K});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("table"));
  r = Scene({"observe", "table", "--depth", dir + "/depth.png", "--color", dir + "/color.png",
             "--intrinsics", K, "--pose", Csv(T_W_C.matrix())});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("1 views"));
  r = Scene({"plan", "table", "--pose", Csv(T_W_C.matrix()), "--count", "4"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("choice"));
  r = Scene(
      {"plan", "table", "--pose", Csv(T_W_C.matrix()), "--count", "4", "--render", "surface"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("choice"));
  r = Scene({"plan", "table", "--pose", Csv(T_W_C.matrix()), "--render", "sparse"});
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.err, HasSubstr("render"));
  r = Scene({"detect", "table", "--out", dir + "/grasps.npy"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/grasps.npy"));
  r = Scene({"export", "table", "--out", dir + "/mesh.ply"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(std::filesystem::file_size(dir + "/mesh.ply"), 1000u);
  r = Scene({"save", "table", "--out", dir + "/table.ngfscene"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = Scene({"load", "copy", "--file", dir + "/table.ngfscene"});
  EXPECT_EQ(r.code, 2) << r.out;  // the default graspness (onnx) is not the saved model's
  EXPECT_THAT(r.err, HasSubstr("geometric"));
  r = Scene({"list"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("table"));
  r = Scene({"info", "table"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = Scene({"stats"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("Observe"));
  r = Scene({"health"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("SERVING"));
  r = Scene({"delete", "table"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = Scene({"info", "table"});
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.err, HasSubstr("no scene 'table'"));
}

TEST_F(ServerCommandsTest, BadFlagsNameTheFlag) {
  auto r = Scene({"create", "x", "--bounds", "1,2"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--bounds"));
  r = Scene({"observe", "x", "--intrinsics", "8,6,10,10,4,3", "--pose", "1,0,0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--pose"));
  r = Scene({"frobnicate"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("frobnicate"));
  r = Scene({"create", "../x"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("scene_id"));
  r = RunCli(RunServeCommand, {"serve", "--workers", "0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("workers"));
  r = RunCli(RunActiveGraspCommand, {"active-grasp", "--robot", "arm"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--robot"));
  r = RunCli(RunActiveGraspCommand, {"active-grasp", "--robot", "ur"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--ur-host"));
}

TEST_F(ServerCommandsTest, ActiveGraspRunsSimulatedAgainstAGivenServer) {
  const std::string out = ::ngf::testing::MakeTempDir() + "/ag";
  auto r = RunCli(RunActiveGraspCommand, {"active-grasp", "--server", address_, "--steps", "1",
                                          "--stop-grasps", "0", "--graspness", "geometric",
                                          "--objects", ::ngf::testing::ObjectsDir(), "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("step  1"));
  EXPECT_THAT(r.out, HasSubstr("against the simulator's truth: AP"));
  EXPECT_TRUE(std::filesystem::exists(out + "/report.json"));
}

}  // namespace
}  // namespace ngf::cli
