// Drives `ngf demo` (RunDemoCommand) in-process for one planning step.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "ngf/active/episode_io.h"
#include "ngf/cli/commands.h"
#include "testing/cli_runner.h"
#include "testing/test_paths.h"

namespace ngf::cli {
namespace {

using ::testing::HasSubstr;

TEST(DemoCommandTest, OneActiveStepWritesTheMeshGraspsTrajectoryAndEpisode) {
  const std::string out = ::ngf::testing::MakeTempDir();
  const auto r = ::ngf::testing::RunCli(
      RunDemoCommand, {"demo", "--objects", ::ngf::testing::ObjectsDir(), "--steps", "1", "--out",
                       out, "--graspness", "geometric"});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_THAT(r.out, HasSubstr("step  0: start view   0"));
  EXPECT_THAT(r.out, HasSubstr("step  1: view"));
  EXPECT_THAT(r.out, HasSubstr("after 2 views: AP"));
  for (const char* f :
       {"mesh_graspness.ply", "mesh_rgb.ply", "scene.ply", "grasps.npy", "grasps.ply",
        "trajectory.svg", "episode.csv", "step_00_view_000_depth.png"}) {
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  }
  EXPECT_FALSE(std::filesystem::exists(out + "/scene.ngfscene"));  // only with --save
  auto episode =
      active::ParseEpisodeCsv(::ngf::testing::ReadFileBytes(out + "/episode.csv"), "episode.csv");
  ASSERT_TRUE(episode.ok()) << episode.status();
  ASSERT_EQ(episode->size(), 1u);
  EXPECT_EQ((*episode)[0].steps.size(), 2u);
  EXPECT_THAT(::ngf::testing::ReadFileBytes(out + "/trajectory.svg"), HasSubstr("<polyline"));
}

TEST(DemoCommandTest, BadFlagsAreRefused) {
  auto r = ::ngf::testing::RunCli(
      RunDemoCommand, {"demo", "--policy", "greedy", "--out", ::ngf::testing::MakeTempDir()});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("greedy"));
  r = ::ngf::testing::RunCli(RunDemoCommand, {"demo", "--scene", "12"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("scene"));
}

}  // namespace
}  // namespace ngf::cli
