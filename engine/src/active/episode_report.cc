// The tables and curves of an episode run.
#include "ngf/active/episode_report.h"

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "ngf/active/episode_io.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "ngf/io/json.h"

namespace ngf::active {
namespace {

// Position of a policy in the tables: AllEpisodePolicies order, unknown names after.
int PolicyRank(const std::string& name) {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (const EpisodePolicy& p : AllEpisodePolicies()) names.push_back(p.name());
    return names;
  }();
  const auto it = std::find(kNames.begin(), kNames.end(), name);
  return static_cast<int>(it - kNames.begin());
}

bool PolicyLess(const std::string& a, const std::string& b) {
  return std::make_tuple(PolicyRank(a), a) < std::make_tuple(PolicyRank(b), b);
}

// test_seen, test_similar, test_novel (the paper's order), others after by name.
bool SplitLess(const std::string& a, const std::string& b) {
  auto rank = [](const std::string& s) {
    return s == "test_seen" ? 0 : s == "test_similar" ? 1 : s == "test_novel" ? 2 : 3;
  };
  return std::make_tuple(rank(a), a) < std::make_tuple(rank(b), b);
}

std::string Pct(double v) { return absl::StrFormat("%.2f", v); }

}  // namespace

std::vector<StepSummary> SummariseSteps(const std::vector<EpisodeResult>& episodes) {
  std::map<std::tuple<std::string, int, std::string, int>, StepSummary> sums;
  for (const EpisodeResult& e : episodes) {
    for (const EpisodeStep& s : e.steps) {
      StepSummary& t = sums[{e.split, PolicyRank(e.policy), e.policy, s.step}];
      t.split = e.split;
      t.policy = e.policy;
      t.step = s.step;
      ++t.episodes;
      t.ap += 100 * s.score.graspnet.ap;
      t.ap08 += 100 * s.score.graspnet.ap_08;
      t.ap04 += 100 * s.score.graspnet.ap_04;
      t.active_ap += 100 * s.score.active.ap;
    }
  }
  std::vector<StepSummary> out;
  for (auto& [key, t] : sums) {
    const double n = t.episodes;
    t.ap /= n, t.ap08 /= n, t.ap04 /= n, t.active_ap /= n;
    out.push_back(t);
  }
  return out;
}

std::vector<RuntimeSummary> SummariseRuntime(const std::vector<EpisodeResult>& episodes) {
  std::map<std::pair<int, std::string>, RuntimeSummary> sums;
  for (const EpisodeResult& e : episodes) {
    RuntimeSummary& r = sums[{PolicyRank(e.policy), e.policy}];
    r.policy = e.policy;
    for (const EpisodeStep& s : e.steps) {
      if (e.policy != "all_views" && s.step == 0) continue;
      // all_views: one record of all its views and one detection, counted per view.
      const int weight = e.policy == "all_views" ? std::max(1, s.views) : 1;
      r.steps += weight;
      r.plan_ms += s.plan_ms;
      r.observe_ms += s.observe_ms;
      r.detect_ms += s.detect_ms;
      r.eval_ms += s.eval_ms;
    }
  }
  std::vector<RuntimeSummary> out;
  for (auto& [key, r] : sums) {
    if (r.steps == 0) continue;
    r.plan_ms /= r.steps, r.observe_ms /= r.steps, r.detect_ms /= r.steps, r.eval_ms /= r.steps;
    out.push_back(r);
  }
  return out;
}

std::string CurvesCsv(const std::vector<StepSummary>& summary) {
  std::string out = "split,policy,step,episodes,ap,ap08,ap04,active_ap\n";
  for (const StepSummary& s : summary) {
    absl::StrAppend(&out, s.split, ",", s.policy, ",", s.step, ",", s.episodes, ",", Pct(s.ap), ",",
                    Pct(s.ap08), ",", Pct(s.ap04), ",", Pct(s.active_ap), "\n");
  }
  return out;
}

std::string Table1Markdown(const std::vector<StepSummary>& summary) {
  int last = 0;
  std::vector<std::string> splits;
  std::vector<std::string> policies;
  for (const StepSummary& s : summary) {
    last = std::max(last, s.step);
    if (std::find(splits.begin(), splits.end(), s.split) == splits.end()) splits.push_back(s.split);
    if (std::find(policies.begin(), policies.end(), s.policy) == policies.end()) {
      policies.push_back(s.policy);
    }
  }
  std::sort(policies.begin(), policies.end(), PolicyLess);
  std::sort(splits.begin(), splits.end(), SplitLess);
  std::string out = absl::StrCat("AP / AP0.8 / AP0.4 (graspnetAPI protocol, %) at step ", last,
                                 "; scenes per cell in brackets.\n\n| policy |");
  std::string rule = "|---|";
  for (const std::string& split : splits) {
    absl::StrAppend(&out, " ", split, " AP | AP0.8 | AP0.4 |");
    absl::StrAppend(&rule, "---|---|---|");
  }
  absl::StrAppend(&out, "\n", rule, "\n");
  for (const std::string& policy : policies) {
    absl::StrAppend(&out, "| ", policy, " |");
    for (const std::string& split : splits) {
      auto it = std::find_if(summary.begin(), summary.end(), [&](const StepSummary& s) {
        return s.split == split && s.policy == policy && s.step == last;
      });
      if (it == summary.end()) {
        absl::StrAppend(&out, " – | – | – |");
      } else {
        absl::StrAppend(&out, " ", Pct(it->ap), " (", it->episodes, ") | ", Pct(it->ap08), " | ",
                        Pct(it->ap04), " |");
      }
    }
    absl::StrAppend(&out, "\n");
  }
  return out;
}

std::string RuntimeMarkdown(const std::vector<RuntimeSummary>& runtime) {
  std::string out =
      "Mean time per step (ms): planning, mapping (Observe), detection, and the evaluation "
      "(not part of a robot's step).\n\n| policy | steps | planning | mapping | detection | "
      "plan + map + detect | evaluation |\n|---|---|---|---|---|---|---|\n";
  for (const RuntimeSummary& r : runtime) {
    absl::StrAppendFormat(&out, "| %s | %d | %.1f | %.1f | %.1f | %.1f | %.1f |\n", r.policy,
                          r.steps, r.plan_ms, r.observe_ms, r.detect_ms,
                          r.plan_ms + r.observe_ms + r.detect_ms, r.eval_ms);
  }
  return out;
}

absl::Status WriteEpisodeReport(const std::string& dir,
                                const std::vector<EpisodeResult>& episodes) {
  std::string all = EpisodeCsvHeader() + "\n";
  for (const EpisodeResult& e : episodes) {
    const std::string csv = FormatEpisodeCsv(e);
    absl::StrAppend(&all, csv.substr(csv.find('\n') + 1));
  }
  const std::vector<StepSummary> steps = SummariseSteps(episodes);
  const std::vector<RuntimeSummary> runtime = SummariseRuntime(episodes);
  io::Json::Array curve;
  for (const StepSummary& s : steps) {
    io::Json j;
    j["split"] = s.split;
    j["policy"] = s.policy;
    j["step"] = s.step;
    j["episodes"] = s.episodes;
    j["ap"] = s.ap;
    j["ap08"] = s.ap08;
    j["ap04"] = s.ap04;
    j["active_ap"] = s.active_ap;
    curve.push_back(std::move(j));
  }
  io::Json::Array times;
  for (const RuntimeSummary& r : runtime) {
    io::Json j;
    j["policy"] = r.policy;
    j["steps"] = r.steps;
    j["plan_ms"] = r.plan_ms;
    j["observe_ms"] = r.observe_ms;
    j["detect_ms"] = r.detect_ms;
    j["eval_ms"] = r.eval_ms;
    times.push_back(std::move(j));
  }
  io::Json summary;
  summary["episodes"] = static_cast<int>(episodes.size());
  summary["steps"] = io::Json(std::move(curve));
  summary["runtime"] = io::Json(std::move(times));
  NGF_RETURN_IF_ERROR(io::WriteFileAtomic(dir + "/episodes.csv", all));
  NGF_RETURN_IF_ERROR(io::WriteFileAtomic(dir + "/curves.csv", CurvesCsv(steps)));
  NGF_RETURN_IF_ERROR(io::WriteFileAtomic(dir + "/table1.md", Table1Markdown(steps)));
  NGF_RETURN_IF_ERROR(io::WriteFileAtomic(dir + "/runtime.md", RuntimeMarkdown(runtime)));
  return io::WriteFileAtomic(dir + "/summary.json", summary.Dump(2) + "\n");
}

}  // namespace ngf::active
