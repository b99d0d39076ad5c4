// Episode CSV files, the results folder, shards and the report tables.
#include "ngf/active/episode_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "ngf/active/episode_report.h"
#include "testing/test_paths.h"

namespace ngf::active {
namespace {

using ::testing::HasSubstr;

EpisodeResult Sample(int scene, const std::string& split, const std::string& policy, double ap0,
                     double ap1) {
  EpisodeResult r{.scene_id = scene, .split = split, .policy = policy, .steps = {}};
  for (int s = 0; s < 2; ++s) {
    EpisodeStep st;
    st.step = s;
    st.view = s == 0 ? 0 : 17;
    st.views = s + 1;
    st.candidates = s == 0 ? 0 : 6;
    st.gain = s == 0 ? std::nan("") : 0.25;
    st.camera_W = Vec3d(0.125, -0.5, 0.375 + s);
    st.score.graspnet.ap = s == 0 ? ap0 : ap1;
    st.score.graspnet.ap_08 = 0.5;
    st.score.graspnet.ap_04 = 0.25;
    st.score.active.ap = 0.125;
    st.score.grasps = 40 + s;
    st.good_grasps = 3 * s;
    st.stop_hint = s == 1;
    st.plan_ms = 10.0 * s;
    st.observe_ms = 400;
    st.detect_ms = 100;
    st.eval_ms = 2;
    r.steps.push_back(st);
  }
  return r;
}

TEST(EpisodeIoTest, CsvRoundTrips) {
  const EpisodeResult a = Sample(100, "test_seen", "random", 0.5, 0.625);
  auto parsed = ParseEpisodeCsv(FormatEpisodeCsv(a), "mem");
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  ASSERT_EQ(parsed->size(), 1u);
  const EpisodeResult& b = (*parsed)[0];
  EXPECT_EQ(b.scene_id, 100);
  EXPECT_EQ(b.split, "test_seen");
  EXPECT_EQ(b.policy, "random");
  ASSERT_EQ(b.steps.size(), 2u);
  EXPECT_TRUE(std::isnan(b.steps[0].gain));
  EXPECT_EQ(b.steps[1].gain, 0.25);
  EXPECT_EQ(b.steps[1].view, 17);
  EXPECT_EQ(b.steps[1].camera_W, Vec3d(0.125, -0.5, 1.375));
  EXPECT_DOUBLE_EQ(b.steps[1].score.graspnet.ap, 0.625);
  EXPECT_EQ(b.steps[1].score.grasps, 41);
  EXPECT_TRUE(b.steps[1].stop_hint);
  EXPECT_EQ(FormatEpisodeCsv(b), FormatEpisodeCsv(a));
}

TEST(EpisodeIoTest, BadCsvNamesTheLineAndColumn) {
  const std::string good = FormatEpisodeCsv(Sample(100, "test_seen", "random", 0.5, 0.5));
  EXPECT_THAT(ParseEpisodeCsv("scene,split\n", "f.csv").status().message(),
              HasSubstr("f.csv line 1"));
  std::string bad_value = good;
  const size_t at = bad_value.find("50.000000");
  bad_value.replace(at, 9, "fifty");
  EXPECT_THAT(ParseEpisodeCsv(bad_value, "f.csv").status().message(),
              HasSubstr("line 2: column ap = 'fifty'"));
  std::string over = good;
  over.replace(over.find("50.000000"), 9, "150.0");
  EXPECT_THAT(ParseEpisodeCsv(over, "f.csv").status().message(),
              HasSubstr("line 2: column ap = 150.0 is outside [0, 100]"));
  std::string nan_time = good;
  nan_time.replace(nan_time.rfind("2.000000"), 8, "nan");
  EXPECT_THAT(ParseEpisodeCsv(nan_time, "f.csv").status().message(),
              HasSubstr("line 3: column eval_ms = nan is outside"));
  std::string short_row = good.substr(0, good.rfind(','));
  EXPECT_THAT(ParseEpisodeCsv(short_row, "f.csv").status().message(),
              HasSubstr("line 3: 23 columns, expected 24"));
}

TEST(EpisodeIoTest, FolderRoundTripsAndRefusesOtherSettings) {
  const std::string dir = ::ngf::testing::MakeTempDir();
  auto empty = ReadEpisodeDir(dir);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
  ASSERT_TRUE(WriteEpisodeFile(dir, Sample(130, "test_similar", "random", 0.5, 0.5)).ok());
  ASSERT_TRUE(WriteEpisodeFile(dir, Sample(100, "test_seen", "random", 0.5, 0.5)).ok());
  ASSERT_TRUE(WriteEpisodeFile(dir, Sample(100, "test_seen", "close_loop", 0.5, 0.5)).ok());
  auto all = ReadEpisodeDir(dir);
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 3u);
  EXPECT_EQ((*all)[0].policy, "close_loop");
  EXPECT_EQ((*all)[2].scene_id, 130);
  ASSERT_TRUE(CheckOrWriteRunKey(dir, "steps=10").ok());
  EXPECT_TRUE(CheckOrWriteRunKey(dir, "steps=10").ok());
  const absl::Status other = CheckOrWriteRunKey(dir, "steps=5");
  EXPECT_EQ(other.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(other.message(), HasSubstr("steps=5"));
  ::ngf::testing::WriteFileBytes(EpisodeFilePath(dir, 140, "random"), "garbage\n");
  EXPECT_THAT(ReadEpisodeDir(dir).status().message(), HasSubstr("scene_140_random.csv line 1"));
}

TEST(EpisodeIoTest, ShardsPartitionTheJobs) {
  EXPECT_FALSE(ParseShard("2/2").ok());
  EXPECT_FALSE(ParseShard("1/0").ok());
  EXPECT_FALSE(ParseShard("-1/3").ok());
  EXPECT_FALSE(ParseShard("a/b").ok());
  EXPECT_THAT(ParseShard("3").status().message(), HasSubstr("--shard=3"));
  for (int n : {1, 2, 3, 7}) {
    std::set<int> seen;
    for (int k = 0; k < n; ++k) {
      auto s = ParseShard(absl::StrCat(k, "/", n));
      ASSERT_TRUE(s.ok());
      for (int j = 0; j < 30; ++j) {
        if (s->Has(j)) {
          EXPECT_TRUE(seen.insert(j).second) << "job " << j << " twice";
        }
      }
    }
    EXPECT_EQ(seen.size(), 30u);
  }
}

TEST(EpisodeReportTest, TablesAverageOverScenesPerSplitAndPolicy) {
  const std::vector<EpisodeResult> episodes = {
      Sample(100, "test_seen", "random", 0.5, 0.25), Sample(101, "test_seen", "random", 0.5, 0.75),
      Sample(100, "test_seen", "graspness_inconsistency", 0.5, 0.875),
      Sample(130, "test_similar", "random", 0.5, 0.125)};
  const std::vector<StepSummary> steps = SummariseSteps(episodes);
  ASSERT_EQ(steps.size(), 6u);  // 3 (split, policy) pairs × 2 steps
  // Ours first, then the baselines in AllEpisodePolicies order.
  EXPECT_EQ(steps[0].policy, "graspness_inconsistency");
  EXPECT_EQ(steps[3].policy, "random");
  EXPECT_EQ(steps[3].episodes, 2);
  EXPECT_DOUBLE_EQ(steps[3].ap, 50.0);  // (25 + 75) / 2 at step 1
  const std::string table = Table1Markdown(steps);
  EXPECT_THAT(table, HasSubstr("at step 1"));
  EXPECT_THAT(table,
              HasSubstr("| graspness_inconsistency | 87.50 (1) | 50.00 | 25.00 | – | – | – |"));
  EXPECT_THAT(table, HasSubstr("| random | 50.00 (2) | 50.00 | 25.00 | 12.50 (1) |"));
  EXPECT_THAT(CurvesCsv(steps), HasSubstr("test_seen,random,1,2,50.00,50.00,25.00,12.50\n"));
  const std::vector<RuntimeSummary> runtime = SummariseRuntime(episodes);
  ASSERT_EQ(runtime.size(), 2u);
  EXPECT_EQ(runtime[1].policy, "random");
  EXPECT_EQ(runtime[1].steps, 3);  // step 0 is not a planning step
  EXPECT_DOUBLE_EQ(runtime[1].plan_ms, 10.0);
  EXPECT_THAT(RuntimeMarkdown(runtime),
              HasSubstr("| random | 3 | 10.0 | 400.0 | 100.0 | 510.0 | 2.0 |"));
  // Splits in the paper's order, not alphabetical.
  std::vector<EpisodeResult> three = episodes;
  three.push_back(Sample(160, "test_novel", "random", 0.5, 0.5));
  const std::string header = Table1Markdown(SummariseSteps(three));
  EXPECT_LT(header.find("test_seen AP"), header.find("test_similar AP"));
  EXPECT_LT(header.find("test_similar AP"), header.find("test_novel AP"));
  const std::string dir = ::ngf::testing::MakeTempDir();
  ASSERT_TRUE(WriteEpisodeReport(dir, episodes).ok());
  auto back = ParseEpisodeCsv(::ngf::testing::ReadFileBytes(dir + "/episodes.csv"), "merged");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->size(), 4u);
  EXPECT_EQ(::ngf::testing::ReadFileBytes(dir + "/table1.md"), table);
  EXPECT_THAT(::ngf::testing::ReadFileBytes(dir + "/summary.json"), HasSubstr("\"runtime\""));
}

}  // namespace
}  // namespace ngf::active
