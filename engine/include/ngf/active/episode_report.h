// The tables of an episode run (paper Table 1, Fig. 4's curves, Table 3's runtime split), from
// the episodes of a results folder (episode_io.h), however many shards wrote them.
//
// Written into the results folder, each atomically:
//   episodes.csv   every step of every episode (EpisodeCsvHeader), sorted by scene and policy
//   curves.csv     split,policy,step,episodes,ap,ap08,ap04,active_ap: means over the scenes
//                  (Fig. 4; all_views appears at its one step)
//   table1.md      AP / AP0.8 / AP0.4 per split and policy at the last step (Table 1)
//   runtime.md     mean time per planning step by stage and policy (Table 3: planning,
//                  mapping, detection; evaluation apart)
//   summary.json   the same figures as curves.csv, with the runtime split per policy
// Figures are percentages. Thread safety: functions.
#ifndef NGF_ACTIVE_EPISODE_REPORT_H_
#define NGF_ACTIVE_EPISODE_REPORT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "ngf/active/episode.h"

namespace ngf::active {

// Means over the episodes of one split and policy at one step.
struct StepSummary {
  std::string split, policy;
  int step = 0;
  int episodes = 0;
  double ap = 0, ap08 = 0, ap04 = 0, active_ap = 0;  // percent
};
// Mean per planning step (steps ≥ 1; all_views: its one step divided by its views) by policy.
struct RuntimeSummary {
  std::string policy;
  int steps = 0;
  double plan_ms = 0, observe_ms = 0, detect_ms = 0, eval_ms = 0;
};

// Sorted by split, policy (in AllEpisodePolicies order, others after by name), step.
std::vector<StepSummary> SummariseSteps(const std::vector<EpisodeResult>& episodes);
std::vector<RuntimeSummary> SummariseRuntime(const std::vector<EpisodeResult>& episodes);

std::string CurvesCsv(const std::vector<StepSummary>& summary);
// The Table 1 layout: one row per policy, AP / AP0.8 / AP0.4 per split, at the largest step.
std::string Table1Markdown(const std::vector<StepSummary>& summary);
std::string RuntimeMarkdown(const std::vector<RuntimeSummary>& runtime);

// Writes the five files above into `dir`.
absl::Status WriteEpisodeReport(const std::string& dir, const std::vector<EpisodeResult>& episodes);

}  // namespace ngf::active

#endif  // NGF_ACTIVE_EPISODE_REPORT_H_
