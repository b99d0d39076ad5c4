// Episode results on disk: one CSV file per (scene, policy) episode, written atomically, so that
// a run can stop anywhere and resume, and shards of a run (an evaluation farm's jobs) can write
// into one folder and be merged.
//
// Layout of a results folder:
//   <dir>/config.txt                     the run's settings (EpisodeRunKey); a resumed or
//                                         sharded run must match it
//   <dir>/episodes/scene_<id>_<policy>.csv   one episode, EpisodeCsvHeader() + one row per step
//
// CSV columns (one row per step): scene, split, policy, step, view, views, candidates, gain,
// camera x y z (W, m), AP AP0.8 AP0.4 (graspnetAPI protocol, percent), active AP AP0.8 AP0.4
// (5 per object, percent), grasps, good_grasps, stop_hint (0/1), plan_ms, observe_ms,
// detect_ms, eval_ms. Numbers are printed with enough digits to read back exactly what the
// tables need (6 decimals); NaN is "nan".
//
// Thread safety: functions; writers of different episodes may run at once.
#ifndef NGF_ACTIVE_EPISODE_IO_H_
#define NGF_ACTIVE_EPISODE_IO_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/active/episode.h"

namespace ngf::active {

std::string EpisodeCsvHeader();
// The header line and one line per step.
std::string FormatEpisodeCsv(const EpisodeResult& result);
// Episodes from CSV text (header first; rows of several episodes are grouped by scene and
// policy in order of appearance). InvalidArgument naming `name`, the line and the column for a
// wrong header, a short row, a value that does not parse, or one out of its range (percentages
// in [0, 100], times in [0, 1e9] ms, counts ≥ 0, view ≥ −1, coordinates within ±1 km, scene in
// [0, 9999], stop 0/1; "nan" only for the gain).
absl::StatusOr<std::vector<EpisodeResult>> ParseEpisodeCsv(const std::string& text,
                                                           const std::string& name);

// <dir>/episodes/scene_<id>_<policy>.csv
std::string EpisodeFilePath(const std::string& dir, int scene_id, const std::string& policy);
// Writes the episode's file atomically (the episodes folder is created when missing).
absl::Status WriteEpisodeFile(const std::string& dir, const EpisodeResult& result);
// Every episode file of `dir`, sorted by scene and then by policy name. An empty list when the
// folder has none; the errors of ParseEpisodeCsv otherwise.
absl::StatusOr<std::vector<EpisodeResult>> ReadEpisodeDir(const std::string& dir);

// Records `key` (the settings that decide the results) in <dir>/config.txt, or checks that
// the one already there is the same: FailedPrecondition naming both when they differ.
absl::Status CheckOrWriteRunKey(const std::string& dir, const std::string& key);

// A shard "K/N" of a run: job j of the run's job list belongs to shard j mod N. K is 0-based
// (Kubernetes' JOB_COMPLETION_INDEX, or a Slurm array 0..N−1).
struct Shard {
  int index = 0, count = 1;
  bool Has(int job) const { return job % count == index; }
};
// InvalidArgument naming the value unless it is "K/N" with 0 ≤ K < N ≤ 100000.
absl::StatusOr<Shard> ParseShard(const std::string& spec);

}  // namespace ngf::active

#endif  // NGF_ACTIVE_EPISODE_IO_H_
