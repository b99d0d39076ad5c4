// Drives `ngf plan` (RunPlanCommand) in-process on a scene saved by `ngf map`.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ngf/cli/commands.h"
#include "ngf/io/json.h"
#include "ngf/planning/candidates.h"
#include "ngf/sim/perception_space.h"
#include "testing/cli_runner.h"
#include "testing/test_paths.h"

namespace ngf::cli {
namespace {

using RunResult = ::ngf::testing::CliResult;

class PlanCommandTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(::ngf::testing::MakeTempDir());
    const RunResult r = ::ngf::testing::RunCli(RunMapCommand, {"map",
                                                               "--objects",
                                                               ::ngf::testing::ObjectsDir(),
                                                               "--walk",
                                                               "0:1",
                                                               "--graspness",
                                                               "geometric",
                                                               "--iterations-first",
                                                               "30",
                                                               "--iterations",
                                                               "10",
                                                               "--rays",
                                                               "500",
                                                               "--downsample",
                                                               "8",
                                                               "--no-eval",
                                                               "--out",
                                                               *dir_,
                                                               "--save",
                                                               *dir_ + "/s.ngfscene"});
    ASSERT_EQ(r.code, 0) << r.err << r.out;
  }
  static void TearDownTestSuite() { delete dir_; }
  static RunResult Plan(std::vector<std::string> words) {
    words.insert(words.begin(),
                 {"plan", "--load", *dir_ + "/s.ngfscene", "--graspness", "geometric"});
    return ::ngf::testing::RunCli(RunPlanCommand, std::move(words));
  }
  static std::string* dir_;
};
std::string* PlanCommandTest::dir_ = nullptr;

TEST_F(PlanCommandTest, ScoresTheRingAndNamesTheChoice) {
  const RunResult r = Plan({"--from-view", "0", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = io::Json::Parse(r.out);
  ASSERT_TRUE(j.ok()) << j.status() << r.out;
  auto space = sim::PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  auto ring = planning::RingCandidates(space->poses(), space->pose(0), {0});
  ASSERT_TRUE(ring.ok());
  auto list = j->GetArray("candidates");
  ASSERT_TRUE(list.ok());
  ASSERT_EQ((*list)->size(), ring->size());
  for (size_t i = 0; i < ring->size(); ++i) {
    EXPECT_EQ(*(**list)[i].GetNumber("view"), (*ring)[i].view_index);
  }
  const double choice = *j->GetNumber("choice");
  EXPECT_GE(choice, 0);
  EXPECT_LT(choice, ring->size());
  const RunResult text = Plan({"--from-view", "0", "--cap", "--count", "4", "--policy", "random"});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("4 candidates"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("next view: candidate"), std::string::npos) << text.out;
  const RunResult surface =
      Plan({"--from-view", "0", "--cap", "--count", "4", "--render", "surface"});
  ASSERT_EQ(surface.code, 0) << surface.err;
  EXPECT_NE(surface.out.find("next view: candidate"), std::string::npos) << surface.out;
}

TEST_F(PlanCommandTest, BadFlagsAreUsageErrorsNamingTheFlag) {
  RunResult r = Plan({"--from-view", "0", "--policy", "greedy"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("'greedy'"), std::string::npos) << r.err;
  r = Plan({"--from-view", "0", "--render", "sparse"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("render"), std::string::npos) << r.err;
  r = Plan({"--from-view", "300"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("from-view"), std::string::npos) << r.err;
  r = Plan({"--from-view", "0", "--count", "3"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--cap"), std::string::npos) << r.err;
  r = ::ngf::testing::RunCli(RunPlanCommand, {"plan", "--load", "/nonexistent.ngfscene",
                                              "--from-view", "0", "--graspness", "geometric"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("nonexistent"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace ngf::cli
