#include "ngf/core/cpu.h"

#include <atomic>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#define NGF_X86 1
#endif

namespace ngf {

const char* IsaName(Isa isa) {
  switch (isa) {
    case Isa::kGeneric:
      return "generic";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
  }
  return "unknown";
}

absl::StatusOr<Isa> ParseIsa(absl::string_view name) {
  const std::string lower = absl::AsciiStrToLower(name);
  for (Isa isa : {Isa::kGeneric, Isa::kAvx2, Isa::kAvx512}) {
    if (lower == IsaName(isa)) return isa;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown kernel ISA '", name, "' (choose generic, avx2 or avx512)"));
}

namespace {

#ifdef NGF_X86
struct Regs {
  uint32_t a = 0, b = 0, c = 0, d = 0;
};

Regs Cpuid(uint32_t leaf, uint32_t subleaf = 0) {
  Regs r;
  if (!__get_cpuid_count(leaf, subleaf, &r.a, &r.b, &r.c, &r.d)) r = Regs{};
  return r;
}

uint64_t Xgetbv0() {
  uint32_t lo, hi;
  __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (uint64_t{hi} << 32) | lo;
}

bool Bit(uint32_t reg, int bit) { return (reg >> bit) & 1u; }

void ReadX86(CpuInfo* info) {
  info->arch = "x86_64";
  const Regs r0 = Cpuid(0);
  char vendor[13] = {};
  std::memcpy(vendor, &r0.b, 4);
  std::memcpy(vendor + 4, &r0.d, 4);
  std::memcpy(vendor + 8, &r0.c, 4);
  info->vendor = vendor;
  const Regs r1 = Cpuid(1);
  const int base_family = (r1.a >> 8) & 0xf, base_model = (r1.a >> 4) & 0xf;
  info->family =
      base_family == 0xf ? base_family + static_cast<int>((r1.a >> 20) & 0xff) : base_family;
  info->model = (base_family == 0x6 || base_family == 0xf)
                    ? (static_cast<int>((r1.a >> 16) & 0xf) << 4) + base_model
                    : base_model;
  info->stepping = r1.a & 0xf;
  const Regs ext = Cpuid(0x80000000);
  if (ext.a >= 0x80000004) {
    char brand[49] = {};
    for (uint32_t i = 0; i < 3; ++i) {
      const Regs b = Cpuid(0x80000002 + i);
      std::memcpy(brand + 16 * i, &b, 16);
    }
    info->brand = brand;
  }
  const bool osxsave = Bit(r1.c, 27);
  const uint64_t xcr0 = osxsave ? Xgetbv0() : 0;
  const bool os_ymm = (xcr0 & 0x6) == 0x6;    // SSE and AVX state
  const bool os_zmm = (xcr0 & 0xe6) == 0xe6;  // + opmask, ZMM_Hi256, Hi16_ZMM
  const Regs r7 = Cpuid(0, 0).a >= 7 ? Cpuid(7, 0) : Regs{};
  const Regs e1 = ext.a >= 0x80000001 ? Cpuid(0x80000001) : Regs{};
  // x86-64-v2: CMPXCHG16B, LAHF/SAHF, POPCNT, SSE3, SSE4.1, SSE4.2, SSSE3.
  const bool v2 = Bit(r1.c, 13) && Bit(e1.c, 0) && Bit(r1.c, 23) && Bit(r1.c, 0) && Bit(r1.c, 19) &&
                  Bit(r1.c, 20) && Bit(r1.c, 9);
  // x86-64-v3: + AVX, AVX2, BMI1, BMI2, F16C, FMA, LZCNT, MOVBE, XSAVE.
  info->x86_64_v3 = v2 && os_ymm && Bit(r1.c, 28) && Bit(r7.b, 5) && Bit(r7.b, 3) && Bit(r7.b, 8) &&
                    Bit(r1.c, 29) && Bit(r1.c, 12) && Bit(e1.c, 5) && Bit(r1.c, 22) &&
                    Bit(r1.c, 26);
  // x86-64-v4: + AVX512F, AVX512BW, AVX512CD, AVX512DQ, AVX512VL.
  info->x86_64_v4 = info->x86_64_v3 && os_zmm && Bit(r7.b, 16) && Bit(r7.b, 30) && Bit(r7.b, 28) &&
                    Bit(r7.b, 17) && Bit(r7.b, 31);
}
#endif

void ReadProcCpuinfo(CpuInfo* info) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key(absl::StripAsciiWhitespace(line.substr(0, colon)));
    if (key == "model name" || key == "Model" || key == "cpu model") {
      info->brand = std::string(absl::StripAsciiWhitespace(line.substr(colon + 1)));
      return;
    }
  }
}

CpuInfo ReadHost() {
  CpuInfo info;
#ifdef NGF_X86
  ReadX86(&info);
#elif defined(__aarch64__)
  info.arch = "aarch64";
#else
  info.arch = "other";
#endif
  if (info.brand.empty()) ReadProcCpuinfo(&info);
  info.brand = std::string(absl::StripAsciiWhitespace(info.brand));
  return info;
}

// Unset NGF_ISA or "auto": the best runnable ISA.
struct IsaState {
  std::atomic<int> active{0};
  absl::Status env_status;
};

IsaState& State() {
  static IsaState* state = [] {
    auto* s = new IsaState;
    Isa chosen = BestIsa();
    const char* env = std::getenv("NGF_ISA");
    if (env != nullptr && *env != '\0' && absl::AsciiStrToLower(env) != "auto") {
      absl::StatusOr<Isa> isa = ParseIsa(env);
      if (!isa.ok()) {
        s->env_status =
            absl::InvalidArgumentError(absl::StrCat("NGF_ISA=", env, ": ", isa.status().message()));
      } else if (!IsaRunnable(*isa)) {
        s->env_status = absl::FailedPreconditionError(
            absl::StrCat("NGF_ISA=", env, ": ", IsaName(*isa), " kernels cannot run here (",
                         IsaCompiled(*isa) ? "the CPU lacks them: " : "not compiled into ngf; ",
                         HostCpu().Description(), ")"));
      } else {
        chosen = *isa;
      }
    }
    s->active.store(static_cast<int>(chosen), std::memory_order_relaxed);
    return s;
  }();
  return *state;
}

}  // namespace

std::string CpuInfo::Description() const {
  std::string d = brand.empty() ? (vendor.empty() ? arch : vendor) : brand;
  if (family != 0 || model != 0) absl::StrAppend(&d, " (family ", family, ", model ", model, ")");
  return d;
}

std::string CpuInfo::Tag() const {
  const std::string d = Description();
  std::string tag;
  for (char c : d) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      tag += c;
    } else if (!tag.empty() && tag.back() != '_') {
      tag += '_';
    }
  }
  while (!tag.empty() && tag.back() == '_') tag.pop_back();
  return tag.empty() ? "unknown" : tag;
}

const CpuInfo& HostCpu() {
  static const CpuInfo* info = new CpuInfo(ReadHost());
  return *info;
}

bool IsaCompiled(Isa isa) {
  switch (isa) {
    case Isa::kGeneric:
      return true;
    case Isa::kAvx2:
#ifdef NGF_KERNELS_AVX2
      return true;
#else
      return false;
#endif
    case Isa::kAvx512:
#ifdef NGF_KERNELS_AVX512
      return true;
#else
      return false;
#endif
  }
  return false;
}

bool IsaRunnable(Isa isa) {
  if (!IsaCompiled(isa)) return false;
  switch (isa) {
    case Isa::kGeneric:
      return true;
    case Isa::kAvx2:
      return HostCpu().x86_64_v3;
    case Isa::kAvx512:
      return HostCpu().x86_64_v4;
  }
  return false;
}

std::vector<Isa> RunnableIsas() {
  std::vector<Isa> out;
  for (Isa isa : {Isa::kGeneric, Isa::kAvx2, Isa::kAvx512}) {
    if (IsaRunnable(isa)) out.push_back(isa);
  }
  return out;
}

Isa BestIsa() { return RunnableIsas().back(); }

Isa ActiveIsa() { return static_cast<Isa>(State().active.load(std::memory_order_relaxed)); }

absl::Status SetActiveIsa(Isa isa) {
  if (!IsaRunnable(isa)) {
    return absl::FailedPreconditionError(
        absl::StrCat(IsaName(isa), " kernels cannot run here: ",
                     IsaCompiled(isa) ? "the CPU lacks them" : "not compiled into this ngf build",
                     " (", HostCpu().Description(), "; runnable: ",
                     absl::StrJoin(RunnableIsas(), ", ",
                                   [](std::string* out, Isa i) { out->append(IsaName(i)); }),
                     ")"));
  }
  State().active.store(static_cast<int>(isa), std::memory_order_relaxed);
  return absl::OkStatus();
}

absl::Status IsaEnvironmentStatus() { return State().env_status; }

ScopedIsa::ScopedIsa(Isa isa) : saved_(ActiveIsa()), status_(SetActiveIsa(isa)) {}
ScopedIsa::~ScopedIsa() {
  if (status_.ok()) (void)SetActiveIsa(saved_);
}

}  // namespace ngf
