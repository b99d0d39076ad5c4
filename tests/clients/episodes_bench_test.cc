// Drives `ngf bench episodes` in-process: a sharded run merged equals the unsharded one, a
// rerun resumes, and other settings in the same folder are refused.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "ngf/cli/commands.h"
#include "testing/cli_runner.h"
#include "testing/test_paths.h"

namespace ngf::cli {
namespace {

using ::ngf::testing::ReadFileBytes;
using ::testing::HasSubstr;

::ngf::testing::CliResult Episodes(const std::string& out, std::vector<std::string> extra) {
  std::vector<std::string> words = {"bench",
                                    "episodes",
                                    "--objects",
                                    ::ngf::testing::ObjectsDir(),
                                    "--scenes=100,130",
                                    "--steps=1",
                                    "--policies=random,close_loop",
                                    "--out=" + out};
  words.insert(words.end(), extra.begin(), extra.end());
  return ::ngf::testing::RunCli(RunBenchCommand, words);
}

// episodes.csv without the timing columns (the last four).
std::string WithoutTimings(const std::string& csv) {
  std::string out;
  for (absl::string_view line : absl::StrSplit(csv, '\n')) {
    std::vector<std::string> f = absl::StrSplit(line, ',');
    if (f.size() > 4) f.resize(f.size() - 4);
    absl::StrAppend(&out, absl::StrJoin(f, ","), "\n");
  }
  return out;
}

TEST(EpisodesBenchTest, ShardsMergedEqualTheUnshardedRunWhichResumes) {
  const std::string whole = ::ngf::testing::MakeTempDir() + "/whole";
  const std::string sharded = ::ngf::testing::MakeTempDir() + "/sharded";
  auto r = Episodes(whole, {});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_THAT(r.out, HasSubstr("RESULT episodes split=test_seen policy=close_loop step=1"));
  for (const char* shard : {"--shard=1/2", "--shard=0/2"}) {
    r = Episodes(sharded, {shard});
    ASSERT_EQ(r.code, 0) << r.err << r.out;
    EXPECT_THAT(r.out, HasSubstr("--merge"));
  }
  r = ::ngf::testing::RunCli(RunBenchCommand, {"bench", "episodes", "--out=" + sharded, "--merge"});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  for (const char* file : {"/table1.md", "/curves.csv"}) {
    EXPECT_EQ(ReadFileBytes(sharded + file), ReadFileBytes(whole + file)) << file;
    EXPECT_FALSE(ReadFileBytes(whole + file).empty());
  }
  EXPECT_EQ(WithoutTimings(ReadFileBytes(sharded + "/episodes.csv")),
            WithoutTimings(ReadFileBytes(whole + "/episodes.csv")));
  EXPECT_THAT(ReadFileBytes(whole + "/table1.md"), HasSubstr("| close_loop |"));
  // A rerun finds every episode on disk.
  const std::string before = ReadFileBytes(whole + "/episodes/scene_130_random.csv");
  r = Episodes(whole, {});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("scene 130 done already"));
  EXPECT_EQ(ReadFileBytes(whole + "/episodes/scene_130_random.csv"), before);
  // Other settings do not mix into the folder.
  r = Episodes(whole, {"--seed=3"});
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("other settings"));
  r = Episodes(whole, {"--shard=2/2"});
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("--shard=2/2"));
}

}  // namespace
}  // namespace ngf::cli
