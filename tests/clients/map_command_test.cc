// Drives `ngf map` (RunMapCommand) in-process on a tiny budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "ngf/cli/commands.h"
#include "ngf/cli/map_setup.h"
#include "ngf/io/ply.h"
#include "ngf/scene/scene.h"
#include "testing/cli_runner.h"
#include "testing/test_paths.h"

namespace ngf::cli {
namespace {

using RunResult = ::ngf::testing::CliResult;

RunResult RunMap(std::vector<std::string> words) {
  words.insert(words.begin(), {"map", "--objects", ::ngf::testing::ObjectsDir()});
  return ::ngf::testing::RunCli(RunMapCommand, std::move(words));
}

TEST(MapCommandTest, MapsAWalkAndWritesMeshRendersAndState) {
  const std::string dir = ::ngf::testing::MakeTempDir();
  const RunResult r =
      RunMap({"--walk", "0:1", "--graspness", "none", "--iterations-first", "30", "--iterations",
              "10", "--rays", "500", "--downsample", "8", "--eval-downsample", "8", "--out", dir,
              "--save", dir + "/s.ngfscene"});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("step   1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rendered depth L1"), std::string::npos);
  EXPECT_NE(r.out.find("mesh accuracy"), std::string::npos);
  auto mesh = io::ReadPly(dir + "/mesh_graspness.ply");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_GT(mesh->num_faces(), 0u);
  EXPECT_NE(mesh->FindScalar("graspness"), nullptr);
  EXPECT_TRUE(std::filesystem::exists(dir + "/view_0000_depth.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/view_0000_graspness.png"));
  auto scene = scene::Scene::Load(dir + "/s.ngfscene", nullptr);
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_EQ((*scene)->num_views(), 2);
}

// The weight-free geometric model as the graspness source (no labels needed with --no-eval):
// the field learns graspness on the objects.
TEST(MapCommandTest, GeometricGraspnessNeedsNoLabels) {
  const std::string dir = ::ngf::testing::MakeTempDir();
  const RunResult r =
      RunMap({"--views", "0", "--graspness", "geometric", "--no-eval", "--iterations-first", "30",
              "--rays", "500", "--downsample", "8", "--cache", dir + "/no_cache", "--out", dir});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("graspness geometric"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/no_cache"));  // no labels were computed
  auto mesh = io::ReadPly(dir + "/mesh_graspness.ply");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const auto* g = mesh->FindScalar("graspness");
  ASSERT_NE(g, nullptr);
  float max_g = 0;
  for (float x : *g) max_g = std::max(max_g, x);
  EXPECT_GT(max_g, 0.3f);
}

TEST(MapCommandTest, BadFlagsAreUsageErrors) {
  RunResult r = RunMap({"--walk", "zero"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--walk"), std::string::npos) << r.err;
  r = RunMap({"--views", "0,999"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("999"), std::string::npos) << r.err;
  r = RunMap({"--graspness", "magic"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("magic"), std::string::npos) << r.err;
  r = RunMap({"--rays", "0", "--views", "0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--rays=0 is out of range [1, 100000]"), std::string::npos) << r.err;
  r = RunMap({"--itertions", "3"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("itertions"), std::string::npos) << r.err;
  r = RunMap({"--alpha", "nerf", "--views", "0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nerf"), std::string::npos) << r.err;
  r = RunMap({"--backward-skip", "2", "--views", "0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--backward-skip=2"), std::string::npos) << r.err;
  r = RunMap({"--sdf-tail", "-1", "--views", "0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--sdf-tail=-1"), std::string::npos) << r.err;
  r = RunMap({"--sdf-center", "many", "--views", "0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("sdf-center"), std::string::npos) << r.err;
}

TEST(MapCommandTest, RenderedGraspnessFlagReachesTheSceneConfig) {
  auto with = Args::FromVector({"--rendered-graspness"}, MapFlags());
  ASSERT_TRUE(with.ok()) << with.status();
  auto c = SceneConfigFromArgs(*with);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_TRUE(c->graspness_on_rendered_depth);
  auto without = Args::FromVector({}, MapFlags());
  ASSERT_TRUE(without.ok());
  EXPECT_FALSE(SceneConfigFromArgs(*without)->graspness_on_rendered_depth);
}

}  // namespace
}  // namespace ngf::cli
