#include <time.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "absl/strings/str_split.h"
#include "ngf/bench/bench.h"

namespace ngf::bench {

void PrintResult(std::ostream& out, const std::string& name,
                 const std::vector<std::pair<std::string, std::string>>& kv) {
  out << "RESULT " << name;
  bool has_isa = false;
  for (const auto& [k, v] : kv) {
    out << " " << k << "=" << v;
    has_isa |= k == "isa";
  }
  if (!has_isa) out << " isa=" << IsaName(ActiveIsa());
  out << " cpu=" << HostCpu().Tag() << std::endl;
}

std::vector<Isa> IsasToCompare(const BenchOptions& options) {
  auto it = options.extra.find("isa");
  if (it == options.extra.end() || it->second != "all") return {};
  std::vector<Isa> isas = RunnableIsas();
  std::reverse(isas.begin(), isas.end());
  return isas;
}

std::string StringFlag(const BenchOptions& o, const std::string& key, const std::string& fallback) {
  auto it = o.extra.find(key);
  return it == o.extra.end() ? fallback : it->second;
}

absl::StatusOr<eval::ContactModel> ContactsFlag(const BenchOptions& o) {
  auto c = eval::ParseContactModel(StringFlag(o, "contacts", "mesh"));
  if (!c.ok())
    return absl::InvalidArgumentError(absl::StrCat("--contacts: ", c.status().message()));
  return *c;
}

absl::StatusOr<std::vector<int>> ParseTestScenes(const std::string& spec, const std::string& flag) {
  std::vector<int> ids;
  for (absl::string_view part : absl::StrSplit(spec, ',')) {
    const std::vector<std::string> ends = absl::StrSplit(part, '-');
    int lo = 0, hi = 0;
    if (ends.empty() || ends.size() > 2 || !absl::SimpleAtoi(ends[0], &lo) ||
        !absl::SimpleAtoi(ends.back(), &hi) || lo < 100 || hi > 189 || lo > hi) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--", flag, "=", spec, ": test scene ids or ranges in [100, 189], e.g. 100-104,130"));
    }
    for (int i = lo; i <= hi; ++i) ids.push_back(i);
  }
  return ids;
}

std::string Fixed(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, value);
  return buf;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

const std::vector<BenchInfo>& AllBenchmarks() {
  static const std::vector<BenchInfo> kAll = {
      {"raycast",
       "primary rays at 1280x720 on a >= 1M-triangle mesh: fast vs per-ray reference",
       RunRaycastBench,
       {},
       {}},
      {"sensor",
       "one 1280x720 RGB-D frame of a 10-object scene, and scene generation",
       RunSensorBench,
       {},
       {}},
      {"eval",
       "GraspNet AP evaluator on a 10-object scene: 50, 200 and 500 grasps",
       RunEvalBench,
       {},
       {}},
      {"labels",
       "object grasp labels and scene collision labels of a test-seen scene",
       RunLabelsBench,
       {},
       {}},
      {"mc",
       "mesh refresh: near-surface vs dense marching cubes of a tabletop TSDF at 5 mm",
       RunMarchingCubesBench,
       {},
       {}},
      {"field",
       "NGF forward+backward per plane set on 1000 rays x 40 samples: fast vs reference; "
       "--isa all compares the kernel ISAs",
       RunFieldBench,
       {},
       {"mapper_only"}},
      {"observe",
       "one Scene::Observe (phases A+B, 50 it, 1000 rays x 40 samples, mesh refresh) by stage; "
       "--isa all compares the kernel ISAs",
       RunObserveBench,
       {"views", "downsample", "backward-skip", "alpha", "twin"},
       {}},
      {"graspness",
       "graspness models per view at 160x90 / 320x180 / 640x360; --data DIR: MAE and AUROC per "
       "test split",
       RunGraspnessBench,
       {"repeats", "data", "model", "objectness"},
       {}},
      {"detect",
       "grasp detection with 1024 seeds on a reconstructed and on the true mesh, by stage",
       RunDetectBench,
       {"repeats"},
       {}},
      {"detect-quality",
       "AP after 1/11/64 views per test split vs the ceiling and the Fig. 5 sampler",
       RunDetectQualityBench,
       {"scenes", "graspness", "threshold", "contacts"},
       {}},
      {"plan",
       "Scene::PlanNext on 16 cap candidates at 160x90: near-surface vs full vs dense, every "
       "policy",
       RunPlanBench,
       {"repeats", "candidates", "band", "front"},
       {}},
      {"server",
       "ngf-server on loopback: PlanNext / Observe over gRPC vs in-process, N scenes x M "
       "clients (p50 / p99, calls/s), --soak S",
       RunServerBench,
       {"scenes", "clients", "rounds", "repeats", "candidates", "soak", "state-dir"},
       {}},
      {"state",
       "the scene state a --state-dir snapshot writes: size vs raw, Serialize / Parse / Save "
       "time after N views at 1280x720",
       RunStateBench,
       {"views", "repeats"},
       {}},
      {"episodes",
       "active grasp episodes per split and policy (Table 1, Fig. 4, Table 3); resumable, "
       "--shard K/N, --merge",
       RunEpisodesBench,
       {"scenes", "splits", "per-split", "policies", "steps", "all-views", "seed", "threshold",
        "contacts", "out", "shard", "jobs", "gain", "gain-threshold", "plan-downsample",
        "plan-render", "model-upsample", "band", "front"},
       {"merge"}},
  };
  return kAll;
}

}  // namespace ngf::bench
