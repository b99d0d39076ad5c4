// The host CPU and the instruction set of ngf's hot kernels (DESIGN §9).
//
// The hot kernels (field tiles, folded branch, sparse Adam, volume rendering) are compiled once
// per kernel ISA and chosen at run time; the rest of ngf is built for baseline x86-64 (or the
// architecture's baseline), so one binary runs on any robot computer or farm node:
//   kGeneric — plain C++ (GCC/Clang vector extensions at the architecture's baseline width:
//              SSE2 on x86-64, NEON on AArch64, scalar elsewhere); compiled on every target.
//   kAvx2    — x86-64-v3: AVX2 + FMA (+ BMI1/2, F16C, LZCNT, MOVBE), 256-bit vectors.
//   kAvx512  — x86-64-v4: AVX-512 F/BW/CD/DQ/VL, 512-bit vectors and mask registers.
// A kernel ISA is *runnable* when it is compiled into this binary and the CPU and the operating
// system support it (CPUID feature bits and the XSAVE state the OS enables, XGETBV).
//
// The active ISA is process-wide. At first use it is NGF_ISA from the environment
// ("avx512", "avx2", "generic" or "auto"; case-insensitive) when that names a runnable ISA,
// else the best runnable one; a bad NGF_ISA is reported by IsaEnvironmentStatus() (and so by
// NeuralGraspnessField::Create and the CLI) instead of being ignored. SetActiveIsa forces an
// ISA at run time (e.g. a benchmark comparing paths, a test running every path).
//
// Thread safety: every function may be called from any thread. Changing the ISA while kernels
// run elsewhere is allowed: each kernel call uses the ISA current at its start, and all ISAs
// compute the same results up to float rounding (tested).
#ifndef NGF_CORE_CPU_H_
#define NGF_CORE_CPU_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace ngf {

enum class Isa : int { kGeneric = 0, kAvx2 = 1, kAvx512 = 2 };
inline constexpr int kNumIsas = 3;

// "generic", "avx2", "avx512".
const char* IsaName(Isa isa);
// Parses "generic" | "avx2" | "avx512" (case-insensitive); InvalidArgument naming the value and
// the choices otherwise.
absl::StatusOr<Isa> ParseIsa(absl::string_view name);

// What CPUID tells of the host (x86-64; on other architectures only `arch` and a model name from
// /proc/cpuinfo where it has one).
struct CpuInfo {
  std::string arch;    // "x86_64", "aarch64", …
  std::string vendor;  // "AuthenticAMD", "GenuineIntel", …
  std::string brand;   // the processor brand string, trimmed ("AMD EPYC 9R14 …")
  int family = 0, model = 0, stepping = 0;  // display family / model (extended fields folded in)
  bool x86_64_v3 = false;                   // every x86-64-v3 feature, with the OS saving YMM state
  bool x86_64_v4 = false;  // x86-64-v3 + AVX-512 F/BW/CD/DQ/VL, with the OS saving ZMM state
  // "AMD EPYC (family 26, model 2)": the brand with family and model, for reports.
  std::string Description() const;
  // Description() with every run of non-alphanumeric characters as one '_', for the
  // space-separated `RESULT … cpu=…` lines of the benchmarks.
  std::string Tag() const;
};
const CpuInfo& HostCpu();

// Kernels of `isa` are compiled into this binary.
bool IsaCompiled(Isa isa);
// Compiled, and supported by this CPU and OS.
bool IsaRunnable(Isa isa);
// The runnable ISAs, lowest first (kGeneric is always among them).
std::vector<Isa> RunnableIsas();
// The highest runnable ISA.
Isa BestIsa();

// The ISA the kernels use now (see the header comment for the first-use default).
Isa ActiveIsa();
// Forces `isa` for every later kernel call. FailedPrecondition naming the ISA and the CPU if it
// is not runnable here (the active ISA is then unchanged).
absl::Status SetActiveIsa(Isa isa);
// OK, or why the NGF_ISA environment variable was refused (unknown name, or an ISA this CPU or
// build lacks); in that case the kernels run on BestIsa().
absl::Status IsaEnvironmentStatus();

// Sets an ISA for a scope and restores the previous one (tests, benchmarks). If `isa` is not
// runnable, nothing changes and status() says why.
class ScopedIsa {
 public:
  explicit ScopedIsa(Isa isa);
  ~ScopedIsa();
  ScopedIsa(const ScopedIsa&) = delete;
  ScopedIsa& operator=(const ScopedIsa&) = delete;
  const absl::Status& status() const { return status_; }

 private:
  Isa saved_;
  absl::Status status_;
};

}  // namespace ngf

#endif  // NGF_CORE_CPU_H_
