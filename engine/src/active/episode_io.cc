// Episode CSV files: formatting, parsing, the results folder and shards.
#include "ngf/active/episode_io.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <system_error>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"

namespace ngf::active {
namespace {

constexpr const char* kColumns[] = {
    "scene",       "split",     "policy",    "step",        "view",        "views",
    "candidates",  "gain",      "x",         "y",           "z",           "ap",
    "ap08",        "ap04",      "active_ap", "active_ap08", "active_ap04", "grasps",
    "good_grasps", "stop_hint", "plan_ms",   "observe_ms",  "detect_ms",   "eval_ms"};
constexpr int kNumColumns = sizeof(kColumns) / sizeof(kColumns[0]);

std::string Num(double v) { return std::isnan(v) ? "nan" : absl::StrFormat("%.6f", v); }

std::string Row(const EpisodeResult& r, const EpisodeStep& s) {
  const eval::ProtocolScore& g = s.score.graspnet;
  const eval::ProtocolScore& a = s.score.active;
  const std::vector<std::string> fields = {absl::StrCat(r.scene_id),
                                           r.split,
                                           r.policy,
                                           absl::StrCat(s.step),
                                           absl::StrCat(s.view),
                                           absl::StrCat(s.views),
                                           absl::StrCat(s.candidates),
                                           Num(s.gain),
                                           Num(s.camera_W.x()),
                                           Num(s.camera_W.y()),
                                           Num(s.camera_W.z()),
                                           Num(100 * g.ap),
                                           Num(100 * g.ap_08),
                                           Num(100 * g.ap_04),
                                           Num(100 * a.ap),
                                           Num(100 * a.ap_08),
                                           Num(100 * a.ap_04),
                                           absl::StrCat(s.score.grasps),
                                           absl::StrCat(s.good_grasps),
                                           s.stop_hint ? "1" : "0",
                                           Num(s.plan_ms),
                                           Num(s.observe_ms),
                                           Num(s.detect_ms),
                                           Num(s.eval_ms)};
  return absl::StrJoin(fields, ",");
}

// Bounds of the columns: what an episode can produce, with room to spare.
constexpr double kMaxGain = 1e12, kMaxCoordinate_m = 1e3, kMaxTime_ms = 1e9;

// Parses one field of a row; the error names the file, line and column.
class RowReader {
 public:
  RowReader(const std::vector<std::string>& fields, const std::string& name, int line)
      : fields_(fields), name_(name), line_(line) {}
  // An integer in [lo, hi].
  absl::Status Int(int col, int* out, int lo = 0, int hi = 1 << 30) const {
    if (!absl::SimpleAtoi(fields_[col], out)) return Bad(col);
    if (*out < lo || *out > hi) return OutOfRange(col, lo, hi);
    return absl::OkStatus();
  }
  // A number in [lo, hi], or "nan" when `nan_ok`.
  absl::Status Number(int col, double* out, double lo, double hi, bool nan_ok = false) const {
    if (nan_ok && fields_[col] == "nan") {
      *out = std::nan("");
      return absl::OkStatus();
    }
    if (!absl::SimpleAtod(fields_[col], out)) return Bad(col);
    if (!(*out >= lo && *out <= hi)) return OutOfRange(col, lo, hi);
    return absl::OkStatus();
  }
  // A percentage in [0, 100], as a fraction.
  absl::Status Percent(int col, double* out) const {
    NGF_RETURN_IF_ERROR(Number(col, out, 0, 100));
    *out /= 100;
    return absl::OkStatus();
  }

 private:
  absl::Status Bad(int col) const {
    return InvalidArgument(name_, " line ", line_, ": column ", kColumns[col], " = '", fields_[col],
                           "' does not parse");
  }
  absl::Status OutOfRange(int col, double lo, double hi) const {
    return InvalidArgument(name_, " line ", line_, ": column ", kColumns[col], " = ", fields_[col],
                           " is outside [", lo, ", ", hi, "]");
  }
  const std::vector<std::string>& fields_;
  const std::string& name_;
  int line_;
};

absl::Status ParseRow(const RowReader& r, EpisodeStep* s) {
  NGF_RETURN_IF_ERROR(r.Int(3, &s->step));
  NGF_RETURN_IF_ERROR(r.Int(4, &s->view, -1));
  NGF_RETURN_IF_ERROR(r.Int(5, &s->views));
  NGF_RETURN_IF_ERROR(r.Int(6, &s->candidates));
  NGF_RETURN_IF_ERROR(r.Number(7, &s->gain, -kMaxGain, kMaxGain, /*nan_ok=*/true));
  for (int k = 0; k < 3; ++k) {
    NGF_RETURN_IF_ERROR(r.Number(8 + k, &s->camera_W[k], -kMaxCoordinate_m, kMaxCoordinate_m));
  }
  NGF_RETURN_IF_ERROR(r.Percent(11, &s->score.graspnet.ap));
  NGF_RETURN_IF_ERROR(r.Percent(12, &s->score.graspnet.ap_08));
  NGF_RETURN_IF_ERROR(r.Percent(13, &s->score.graspnet.ap_04));
  NGF_RETURN_IF_ERROR(r.Percent(14, &s->score.active.ap));
  NGF_RETURN_IF_ERROR(r.Percent(15, &s->score.active.ap_08));
  NGF_RETURN_IF_ERROR(r.Percent(16, &s->score.active.ap_04));
  NGF_RETURN_IF_ERROR(r.Int(17, &s->score.grasps));
  NGF_RETURN_IF_ERROR(r.Int(18, &s->good_grasps));
  int stop = 0;
  NGF_RETURN_IF_ERROR(r.Int(19, &stop, 0, 1));
  s->stop_hint = stop != 0;
  NGF_RETURN_IF_ERROR(r.Number(20, &s->plan_ms, 0, kMaxTime_ms));
  NGF_RETURN_IF_ERROR(r.Number(21, &s->observe_ms, 0, kMaxTime_ms));
  NGF_RETURN_IF_ERROR(r.Number(22, &s->detect_ms, 0, kMaxTime_ms));
  return r.Number(23, &s->eval_ms, 0, kMaxTime_ms);
}

}  // namespace

std::string EpisodeCsvHeader() {
  return absl::StrJoin(std::begin(kColumns), std::end(kColumns), ",");
}

std::string FormatEpisodeCsv(const EpisodeResult& result) {
  std::string out = EpisodeCsvHeader() + "\n";
  for (const EpisodeStep& s : result.steps) absl::StrAppend(&out, Row(result, s), "\n");
  return out;
}

absl::StatusOr<std::vector<EpisodeResult>> ParseEpisodeCsv(const std::string& text,
                                                           const std::string& name) {
  std::vector<std::string> lines = absl::StrSplit(text, '\n');
  while (!lines.empty() && absl::StripAsciiWhitespace(lines.back()).empty()) lines.pop_back();
  if (lines.empty() || absl::StripTrailingAsciiWhitespace(lines[0]) != EpisodeCsvHeader()) {
    return InvalidArgument(name, " line 1: the header must be '", EpisodeCsvHeader(), "'");
  }
  std::vector<EpisodeResult> episodes;
  std::map<std::pair<int, std::string>, size_t> index;
  for (size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i + 1);
    const std::vector<std::string> fields =
        absl::StrSplit(absl::StripTrailingAsciiWhitespace(lines[i]), ',');
    if (static_cast<int>(fields.size()) != kNumColumns) {
      return InvalidArgument(name, " line ", line, ": ", fields.size(), " columns, expected ",
                             kNumColumns);
    }
    const RowReader reader(fields, name, line);
    int scene_id = 0;
    NGF_RETURN_IF_ERROR(reader.Int(0, &scene_id, 0, 9999));
    const std::string& policy = fields[2];
    if (fields[1].empty() || policy.empty()) {
      return InvalidArgument(name, " line ", line, ": empty split or policy");
    }
    auto [it, inserted] = index.try_emplace({scene_id, policy}, episodes.size());
    if (inserted) {
      episodes.push_back({.scene_id = scene_id, .split = fields[1], .policy = policy, .steps = {}});
    }
    EpisodeStep step;
    NGF_RETURN_IF_ERROR(ParseRow(reader, &step));
    episodes[it->second].steps.push_back(step);
  }
  return episodes;
}

std::string EpisodeFilePath(const std::string& dir, int scene_id, const std::string& policy) {
  return absl::StrCat(dir, "/episodes/scene_", scene_id, "_", policy, ".csv");
}

absl::Status WriteEpisodeFile(const std::string& dir, const EpisodeResult& result) {
  std::error_code ec;
  std::filesystem::create_directories(dir + "/episodes", ec);
  if (ec) return Internal("cannot create ", dir, "/episodes: ", ec.message());
  return io::WriteFileAtomic(EpisodeFilePath(dir, result.scene_id, result.policy),
                             FormatEpisodeCsv(result));
}

absl::StatusOr<std::vector<EpisodeResult>> ReadEpisodeDir(const std::string& dir) {
  std::vector<EpisodeResult> all;
  const std::filesystem::path folder = std::filesystem::path(dir) / "episodes";
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) return all;
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".csv") {
      files.push_back(entry.path().string());
    }
  }
  if (ec) return Internal("cannot list ", folder.string(), ": ", ec.message());
  for (const std::string& f : files) {
    NGF_ASSIGN_OR_RETURN(const std::string text, io::ReadFile(f));
    NGF_ASSIGN_OR_RETURN(std::vector<EpisodeResult> episodes, ParseEpisodeCsv(text, f));
    for (EpisodeResult& e : episodes) all.push_back(std::move(e));
  }
  std::sort(all.begin(), all.end(), [](const EpisodeResult& a, const EpisodeResult& b) {
    return std::tie(a.scene_id, a.policy) < std::tie(b.scene_id, b.policy);
  });
  return all;
}

absl::Status CheckOrWriteRunKey(const std::string& dir, const std::string& key) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Internal("cannot create ", dir, ": ", ec.message());
  const std::string path = dir + "/config.txt";
  if (std::filesystem::exists(path, ec)) {
    NGF_ASSIGN_OR_RETURN(const std::string existing, io::ReadFile(path));
    if (absl::StripTrailingAsciiWhitespace(existing) != absl::StripTrailingAsciiWhitespace(key)) {
      return FailedPrecondition(path, " holds the results of other settings ('",
                                absl::StripTrailingAsciiWhitespace(existing), "'; this run: '", key,
                                "'): use another folder");
    }
    return absl::OkStatus();
  }
  return io::WriteFileAtomic(path, key + "\n");
}

absl::StatusOr<Shard> ParseShard(const std::string& spec) {
  const std::vector<std::string> parts = absl::StrSplit(spec, '/');
  Shard s;
  if (parts.size() != 2 || !absl::SimpleAtoi(parts[0], &s.index) ||
      !absl::SimpleAtoi(parts[1], &s.count) || s.count < 1 || s.count > 100000 || s.index < 0 ||
      s.index >= s.count) {
    return InvalidArgument("--shard=", spec, ": must be K/N with 0 ≤ K < N (K 0-based)");
  }
  return s;
}

}  // namespace ngf::active
