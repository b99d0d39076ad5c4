// The kernels' vector math (core/kernel_simd.h) compiled once per kernel ISA for
// simd_math_test.cc: Exp, Tanh, Logistic and ReduceAdd over arrays.
#include "core/kernel_simd.h"

namespace ngf::testing::NGF_ISA_NS {

using namespace ::ngf::simd::NGF_ISA_NS;  // NOLINT(build/namespaces)

// y[i] = f(x[i]) for f = 0 exp, 1 tanh, 2 logistic (n any).
void ApplyMath(int f, const float* x, float* y, int n) {
  for (int i = 0; i < n; ++i) y[i] = x[i];
  if (f == 0) MapInPlace(y, n, [](VF v) { return Exp(v); });
  if (f == 1) MapInPlace(y, n, [](VF v) { return Tanh(v); });
  if (f == 2) MapInPlace(y, n, [](VF v) { return Logistic(v); });
}

// The sum of the kLanes floats at x by ReduceAdd.
float SumLanes(const float* x) { return ReduceAdd(Load(x)); }
int Lanes() { return kLanes; }

}  // namespace ngf::testing::NGF_ISA_NS
