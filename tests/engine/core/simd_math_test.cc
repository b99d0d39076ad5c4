// The kernels' exp, tanh and logistic against double precision, and the lane sum, on every
// kernel ISA (simd_math_kernels.cc is compiled once per ISA into this test).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ngf/core/cpu.h"

namespace ngf::testing {
#define NGF_DECLARE_MATH(ns)                              \
  namespace ns {                                          \
  void ApplyMath(int f, const float* x, float* y, int n); \
  float SumLanes(const float* x);                         \
  int Lanes();                                            \
  }
NGF_DECLARE_MATH(generic)
NGF_DECLARE_MATH(avx2)
NGF_DECLARE_MATH(avx512)

namespace {

struct MathFns {
  void (*apply)(int, const float*, float*, int);
  float (*sum)(const float*);
  int (*lanes)();
};

MathFns FnsFor(Isa isa) {
  switch (isa) {
#ifdef NGF_KERNELS_AVX512
    case Isa::kAvx512:
      return {avx512::ApplyMath, avx512::SumLanes, avx512::Lanes};
#endif
#ifdef NGF_KERNELS_AVX2
    case Isa::kAvx2:
      return {avx2::ApplyMath, avx2::SumLanes, avx2::Lanes};
#endif
    default:
      return {generic::ApplyMath, generic::SumLanes, generic::Lanes};
  }
}

double UlpsOff(float got, double want) {
  const float w = static_cast<float>(want);
  const double ulp = std::nextafter(w, std::numeric_limits<float>::infinity()) - w;
  return std::abs(got - want) / ulp;
}

class SimdMathTest : public ::testing::TestWithParam<Isa> {};

TEST_P(SimdMathTest, ExpTanhLogisticWithinAFewUlpOfDouble) {
  const MathFns fns = FnsFor(GetParam());
  std::vector<float> x;
  for (double v = -110; v < 90; v += 0.00731) x.push_back(static_cast<float>(v));
  for (double v = -0.3; v < 0.3; v += 1e-5) x.push_back(static_cast<float>(v));
  x.push_back(0.0f);
  x.push_back(-0.0f);
  const int n = static_cast<int>(x.size());  // not a multiple of the lanes: the tail path too
  std::vector<float> y(n);
  double worst[3] = {0, 0, 0};
  for (int f = 0; f < 3; ++f) {
    fns.apply(f, x.data(), y.data(), n);
    for (int i = 0; i < n; ++i) {
      const double xd = x[i];
      const double want =
          f == 0 ? std::exp(xd) : (f == 1 ? std::tanh(xd) : 1 / (1 + std::exp(-xd)));
      if (f == 0 && !(want > 1.2e-38 && want < 3.4e38)) continue;  // subnormal / overflow: below
      if (f == 2 && !(want > 1.2e-38)) continue;
      if (want == 0) {
        ASSERT_EQ(y[i], 0.0f) << "f" << f << " at " << x[i];
        continue;
      }
      worst[f] = std::max(worst[f], UlpsOff(y[i], want));
    }
  }
  EXPECT_LE(worst[0], 2.0) << "exp";
  EXPECT_LE(worst[1], 8.0) << "tanh";
  EXPECT_LE(worst[2], 4.0) << "logistic";
  std::cout << IsaName(GetParam()) << ": exp " << worst[0] << ", tanh " << worst[1] << ", logistic "
            << worst[2] << " ulp\n";
}

TEST_P(SimdMathTest, LimitsAndNaN) {
  const MathFns fns = FnsFor(GetParam());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> x = {89.0f, -104.0f, nan, -20.0f, 20.0f, -100.0f, 100.0f};
  std::vector<float> e(x.size()), t(x.size()), l(x.size());
  fns.apply(0, x.data(), e.data(), static_cast<int>(x.size()));
  fns.apply(1, x.data(), t.data(), static_cast<int>(x.size()));
  fns.apply(2, x.data(), l.data(), static_cast<int>(x.size()));
  EXPECT_EQ(e[0], std::numeric_limits<float>::infinity());
  EXPECT_EQ(e[1], 0.0f);
  EXPECT_TRUE(std::isnan(e[2]));
  EXPECT_TRUE(std::isnan(t[2]));
  EXPECT_TRUE(std::isnan(l[2]));
  EXPECT_EQ(t[3], -1.0f);
  EXPECT_EQ(t[4], 1.0f);
  EXPECT_EQ(l[5], 0.0f);
  EXPECT_EQ(l[6], 1.0f);
}

TEST_P(SimdMathTest, LaneSum) {
  const MathFns fns = FnsFor(GetParam());
  const int lanes = fns.lanes();
  std::vector<float> v(lanes);
  double want = 0;
  for (int i = 0; i < lanes; ++i) {
    v[i] = 0.25f * static_cast<float>(i + 1);  // exact in float: the sum is exact in any order
    want += v[i];
  }
  EXPECT_EQ(fns.sum(v.data()), want);
  // The generic copy is as wide as the build's own flags allow (4 at baseline x86-64, 8 in the
  // -march=x86-64-v3 tree).
  if (GetParam() == Isa::kGeneric) {
    EXPECT_TRUE(lanes == 4 || lanes == 8 || lanes == 16) << lanes;
  } else {
    EXPECT_EQ(lanes, GetParam() == Isa::kAvx512 ? 16 : 8);
  }
}

INSTANTIATE_TEST_SUITE_P(Isa, SimdMathTest, ::testing::ValuesIn(RunnableIsas()),
                         [](const auto& info) { return std::string(IsaName(info.param)); });

}  // namespace
}  // namespace ngf::testing
