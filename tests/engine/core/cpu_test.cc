#include "ngf/core/cpu.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "absl/strings/str_split.h"
#include "ngf/field/field.h"
#include "ngf/render/volume.h"

namespace ngf {
namespace {

TEST(IsaTest, NamesParseCaseInsensitivelyAndBadOnesAreNamed) {
  for (Isa isa : {Isa::kGeneric, Isa::kAvx2, Isa::kAvx512}) {
    EXPECT_EQ(*ParseIsa(IsaName(isa)), isa);
  }
  EXPECT_EQ(*ParseIsa("AVX2"), Isa::kAvx2);
  const absl::StatusOr<Isa> bad = ParseIsa("sse9");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("'sse9'"), std::string::npos) << bad.status();
  EXPECT_NE(bad.status().message().find("generic, avx2 or avx512"), std::string::npos);
}

// The x86-64-v3 / v4 levels from CPUID + XGETBV agree with the kernel's view of the CPU
// (/proc/cpuinfo flags, which Linux clears for features the OS does not enable). LZCNT ("abm")
// is left out: some kernels under hypervisors omit the flag while CPUID reports the instruction
// and it runs (seen on the 2-vCPU EPYC machine of record).
TEST(IsaTest, CpuLevelsAgreeWithProcCpuinfo) {
  const CpuInfo& cpu = HostCpu();
  std::ifstream in("/proc/cpuinfo");
  std::string line, flags_line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) == 0) {
      flags_line = line.substr(line.find(':') + 1);
      break;
    }
  }
  if (cpu.arch != "x86_64" || flags_line.empty()) GTEST_SKIP() << "not x86-64 Linux";
  const std::vector<std::string> words = absl::StrSplit(flags_line, ' ', absl::SkipEmpty());
  const std::set<std::string> flags(words.begin(), words.end());
  auto all = [&](std::initializer_list<const char*> names) {
    for (const char* n : names) {
      if (!flags.count(n)) return false;
    }
    return true;
  };
  const bool v3 = all({"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "movbe", "xsave", "cx16",
                       "lahf_lm", "popcnt", "pni", "sse4_1", "sse4_2", "ssse3"});
  const bool v4 = v3 && all({"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"});
  EXPECT_EQ(cpu.x86_64_v3, v3);
  EXPECT_EQ(cpu.x86_64_v4, v4);
  EXPECT_FALSE(cpu.vendor.empty());
  std::cout << "cpu: " << cpu.Description() << " (tag " << cpu.Tag() << "), v3 " << v3 << ", v4 "
            << v4 << "\n";
}

// Every ISA this CPU supports and the build compiles is selectable, and then really runs the
// field's and the renderer's kernels; the x86-64 build compiles all three (NGF_KERNEL_ISAS).
TEST(IsaTest, EverySupportedIsaIsSelectableAndRunsItsKernels) {
  const std::vector<std::string> compiled = absl::StrSplit(NGF_TEST_KERNEL_ISAS, ',');
  const std::set<std::string> built(compiled.begin(), compiled.end());
  const CpuInfo& cpu = HostCpu();
  const bool supported[kNumIsas] = {true, cpu.x86_64_v3, cpu.x86_64_v4};
  const Isa saved = ActiveIsa();
  for (Isa isa : {Isa::kGeneric, Isa::kAvx2, Isa::kAvx512}) {
    SCOPED_TRACE(IsaName(isa));
    EXPECT_EQ(IsaCompiled(isa), built.count(IsaName(isa)) > 0);
    EXPECT_EQ(IsaRunnable(isa), IsaCompiled(isa) && supported[static_cast<int>(isa)]);
    if (!IsaRunnable(isa)) continue;
    ASSERT_TRUE(SetActiveIsa(isa).ok());
    EXPECT_EQ(ActiveIsa(), isa);
    EXPECT_EQ(field::KernelIsa(), isa);
    EXPECT_EQ(render::KernelIsa(), isa);
  }
  ASSERT_TRUE(SetActiveIsa(saved).ok());
  EXPECT_EQ(BestIsa(), RunnableIsas().back());
  EXPECT_EQ(RunnableIsas().front(), Isa::kGeneric);
}

// Asking for an ISA that cannot run here is an error naming the ISA and the CPU, and changes
// nothing. (On a CPU and build that run every ISA this has nothing to ask for; the second CI
// tree compiles fewer ISAs to exercise it.)
TEST(IsaTest, AnUnrunnableIsaIsRefusedClearly) {
  const Isa saved = ActiveIsa();
  int refused = 0;
  for (Isa isa : {Isa::kGeneric, Isa::kAvx2, Isa::kAvx512}) {
    if (IsaRunnable(isa)) continue;
    ++refused;
    const absl::Status s = SetActiveIsa(isa);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_NE(s.message().find(IsaName(isa)), std::string::npos) << s;
    EXPECT_NE(s.message().find(HostCpu().Description()), std::string::npos) << s;
    EXPECT_EQ(ActiveIsa(), saved);
    ScopedIsa scoped(isa);
    EXPECT_FALSE(scoped.status().ok());
    EXPECT_EQ(ActiveIsa(), saved);
  }
  std::cout << refused << " ISA(s) not runnable here\n";
}

TEST(IsaTest, ScopedIsaRestores) {
  const Isa saved = ActiveIsa();
  {
    ScopedIsa generic(Isa::kGeneric);
    ASSERT_TRUE(generic.status().ok());
    EXPECT_EQ(ActiveIsa(), Isa::kGeneric);
    EXPECT_EQ(field::KernelIsa(), Isa::kGeneric);
  }
  EXPECT_EQ(ActiveIsa(), saved);
}

TEST(IsaTest, CpuTagHasNoSpaces) {
  const std::string tag = HostCpu().Tag();
  EXPECT_FALSE(tag.empty());
  EXPECT_EQ(tag.find(' '), std::string::npos);
  EXPECT_EQ(tag.find('='), std::string::npos);
}

}  // namespace
}  // namespace ngf
