// Running kernel tests once per ISA (DESIGN §9): every fast-vs-reference, finite-difference and
// shortcut test is a TEST_P of an ngf::testing::IsaTest fixture, instantiated with
// NGF_INSTANTIATE_PER_ISA over every kernel ISA this host can run (ngf::RunnableIsas()), so an
// AVX-512 machine tests the AVX-512, AVX2 and generic kernels in one ctest run. The instance
// names end in /generic, /avx2, /avx512.
#ifndef NGF_TESTS_TESTING_ISA_H_
#define NGF_TESTS_TESTING_ISA_H_

#include <gtest/gtest.h>

#include <ostream>
#include <string>
#include <tuple>

#include "ngf/core/cpu.h"

namespace ngf::testing {

// Sets the parameter's ISA for the test and restores the previous one afterwards.
class IsaTest : public ::testing::TestWithParam<Isa> {
 protected:
  void SetUp() override;
  void TearDown() override;
  Isa isa() const { return GetParam(); }

 private:
  Isa saved_ = Isa::kGeneric;
};

// "generic", "avx2", "avx512" as a test-name suffix.
std::string IsaParamName(const ::testing::TestParamInfo<Isa>& info);

}  // namespace ngf::testing

namespace ngf {
// gtest prints Isa parameters by name.
inline void PrintTo(Isa isa, std::ostream* os) { *os << IsaName(isa); }
}  // namespace ngf

#define NGF_INSTANTIATE_PER_ISA(Fixture)                                             \
  INSTANTIATE_TEST_SUITE_P(Isa, Fixture, ::testing::ValuesIn(::ngf::RunnableIsas()), \
                           ::ngf::testing::IsaParamName)

#endif  // NGF_TESTS_TESTING_ISA_H_
