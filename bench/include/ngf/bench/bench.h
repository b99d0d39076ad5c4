// Macro benchmarks run by `ngf bench <name>`. Each prints progress lines and
// ends with one line per headline figure (DESIGN §8):
//   RESULT <name> <key>=<value> [<key>=<value> …]
#ifndef NGF_BENCH_BENCH_H_
#define NGF_BENCH_BENCH_H_

#include <functional>
#include <limits>
#include <map>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "ngf/core/cpu.h"
#include "ngf/eval/detection_score.h"

namespace ngf::bench {

struct BenchOptions {
  bool quick = false;                        // reduced version, < 1 minute
  int threads = 0;                           // 0 = all hardware threads
  std::string objects_dir;                   // shared/data/objects
  std::map<std::string, std::string> extra;  // benchmark-specific --key=value flags
};

// Prints "RESULT <name> k=v ..." to `out` with the pairs in the given order, then
// isa=<ActiveIsa()> (unless the pairs name an isa) and cpu=<HostCpu().Tag()>.
void PrintResult(std::ostream& out, const std::string& name,
                 const std::vector<std::pair<std::string, std::string>>& kv);
// With `--isa all` (field and observe): every runnable kernel ISA, best first, which the
// benchmark runs in turns; otherwise empty (the benchmark runs the active ISA once; `ngf bench
// --isa X` sets it for the whole run).
std::vector<Isa> IsasToCompare(const BenchOptions& options);
// A numeric --key=value of the benchmark (BenchOptions::extra), or `fallback` when absent.
// InvalidArgument naming the key when the value is not a number of type T (an integer for
// integral T) or lies outside [lo, hi] (NaN never lies inside).
template <typename T>
absl::StatusOr<T> NumberFlag(const BenchOptions& o, const std::string& key, T fallback,
                             T lo = std::numeric_limits<T>::lowest(),
                             T hi = std::numeric_limits<T>::max()) {
  auto it = o.extra.find(key);
  if (it == o.extra.end()) return fallback;
  T v = 0;
  bool ok = false;
  if constexpr (std::is_integral_v<T>) {
    ok = absl::SimpleAtoi(it->second, &v);
  } else {
    ok = absl::SimpleAtod(it->second, &v);
  }
  if (!ok) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", key, " must be ", std::is_integral_v<T> ? "an integer" : "a number",
                     ", got '", it->second, "'"));
  }
  if (!(v >= lo && v <= hi)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", key, "=", it->second, ": must be in [", lo, ", ", hi, "]"));
  }
  return v;
}

// A string --key=value of the benchmark, or `fallback` when absent.
std::string StringFlag(const BenchOptions& o, const std::string& key, const std::string& fallback);
// --contacts mesh (default) | graspnet: the force-closure contact model of the scores.
absl::StatusOr<eval::ContactModel> ContactsFlag(const BenchOptions& o);

// Test scene ids from "100-104,130,…" (ids or ranges in [100, 189]); InvalidArgument naming
// --<flag> and the spec otherwise.
absl::StatusOr<std::vector<int>> ParseTestScenes(const std::string& spec, const std::string& flag);

// Formats a double with `digits` decimals.
std::string Fixed(double value, int digits = 3);
// Median of `values` (mean of the middle two for even sizes; 0 when empty).
double Median(std::vector<double> values);
// CPU seconds used by the whole process (all threads) so far.
double ProcessCpuSeconds();
// A machine-speed index: M samples/s of the scalar double-precision reference field
// (field::ReferenceField, geometry forward + backward) on one thread over a fixed point set of
// a small field (10 000 samples), best of three rounds of ≈ 25–40 ms; leaves no memory behind. The
// machine's speed drifts between runs (±25 % seen on the machine of record); benchmarks print this
// beside their figures so that runs on one machine can be compared at equal speed.
double MachineSpeedIndex();

struct BenchInfo {
  std::string name;
  std::string summary;
  std::function<absl::Status(const BenchOptions&, std::ostream&)> run;
  // The benchmark's own --key=value flags and bare --switches (BenchOptions::extra; the
  // benchmark parses the values); `ngf bench` refuses any other.
  std::vector<std::string> flags;
  std::vector<std::string> switches;
};
// Every macro benchmark, in the order `ngf bench --help` lists them.
const std::vector<BenchInfo>& AllBenchmarks();

// Individual benchmarks (bench/macro/<name>_bench.cc).
absl::Status RunRaycastBench(const BenchOptions& options, std::ostream& out);
absl::Status RunSensorBench(const BenchOptions& options, std::ostream& out);
absl::Status RunEvalBench(const BenchOptions& options, std::ostream& out);
absl::Status RunLabelsBench(const BenchOptions& options, std::ostream& out);
absl::Status RunFieldBench(const BenchOptions& options, std::ostream& out);
absl::Status RunMarchingCubesBench(const BenchOptions& options, std::ostream& out);
absl::Status RunObserveBench(const BenchOptions& options, std::ostream& out);
absl::Status RunGraspnessBench(const BenchOptions& options, std::ostream& out);
absl::Status RunDetectBench(const BenchOptions& options, std::ostream& out);
absl::Status RunDetectQualityBench(const BenchOptions& options, std::ostream& out);
absl::Status RunEpisodesBench(const BenchOptions& options, std::ostream& out);
absl::Status RunPlanBench(const BenchOptions& options, std::ostream& out);
absl::Status RunServerBench(const BenchOptions& options, std::ostream& out);
absl::Status RunStateBench(const BenchOptions& options, std::ostream& out);

}  // namespace ngf::bench

#endif  // NGF_BENCH_BENCH_H_
