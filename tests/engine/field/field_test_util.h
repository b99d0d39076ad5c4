// Shared helpers of the field tests.
#ifndef NGF_TESTS_ENGINE_FIELD_FIELD_TEST_UTIL_H_
#define NGF_TESTS_ENGINE_FIELD_FIELD_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/field/field.h"
#include "ngf/reference/reference_field.h"

namespace ngf::field::testing {

// A small field with unequal axis lengths (so transposed planes would be caught) and grid
// sizes that are not multiples of anything: geometry/graspness coarse (7, 4, 2), fine
// (26, 18, 8) texels; appearance coarse (6, 4, 2), fine (21, 15, 6).
inline FieldConfig SmallConfig(float init_std = 0.01f, uint64_t seed = 7) {
  FieldConfig c;
  c.bounds_W = Bounds3f(Vec3f(-0.3f, -0.2f, -0.01f), Vec3f(0.3f, 0.2f, 0.15f));
  c.bound_dividable_m = 0.05f;
  c.coarse_res_m = 0.09f;
  c.fine_res_m = 0.025f;
  c.color_coarse_res_m = 0.1f;
  c.color_fine_res_m = 0.03f;
  c.init_std = init_std;
  c.seed = seed;
  return c;
}

inline NeuralGraspnessField MakeField(const FieldConfig& c) {
  absl::StatusOr<NeuralGraspnessField> f = NeuralGraspnessField::Create(c);
  EXPECT_TRUE(f.ok()) << f.status();
  return *std::move(f);
}

// n points, a share `outside` of them up to 0.15 m outside the enlarged box on some axis.
inline std::vector<Vec3f> RandomPoints(Rng& rng, int n, const Bounds3f& box, double outside = 0.2) {
  std::vector<Vec3f> pts(n);
  for (Vec3f& p : pts) {
    const bool out = rng.Uniform() < outside;
    for (int i = 0; i < 3; ++i) {
      const double pad = out ? 0.15 : 0.0;
      p[i] = static_cast<float>(rng.Uniform(box.min[i] - pad, box.max[i] + pad));
    }
  }
  return pts;
}

inline std::vector<float> RandomVector(Rng& rng, size_t n, double scale = 1.0) {
  std::vector<float> v(n);
  for (float& x : v) x = static_cast<float>(rng.Uniform(-scale, scale));
  return v;
}

// Checks |a_i − b_i| ≤ rtol·(|b_i| + max_j |b_j|): a relative tolerance per element, with the
// array's largest magnitude as the floor for entries near zero (norm-wise relative error).
template <typename A, typename B>
::testing::AssertionResult AllClose(const A& a, const B& b, double rtol, const std::string& what) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << what << ": sizes " << a.size() << " vs " << b.size();
  }
  double scale = 0;
  for (size_t i = 0; i < b.size(); ++i) scale = std::max(scale, std::abs(double(b[i])));
  size_t bad = 0, first = 0;
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = std::abs(double(a[i]) - double(b[i]));
    const double tol = rtol * (std::abs(double(b[i])) + scale);
    if (!(d <= tol)) {
      if (bad++ == 0) first = i;
    }
    if (scale > 0) worst = std::max(worst, d / scale);
  }
  if (bad > 0) {
    return ::testing::AssertionFailure()
           << what << ": " << bad << " of " << a.size() << " entries differ; first at " << first
           << ": " << a[first] << " vs " << b[first] << " (scale " << scale << ")";
  }
  return ::testing::AssertionSuccess() << what << ": worst |diff|/max = " << worst;
}

inline bool BitEqual(absl::Span<const float> a, absl::Span<const float> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// The dense plane gradient of a branch as a vector (zeros if never allocated).
inline std::vector<float> DensePlaneGrad(const FieldGradients& g, int branch) {
  absl::Span<const float> s = g.plane_grad(branch);
  if (s.empty()) return std::vector<float>(size_t{g.num_texels(branch)} * kChannels, 0.0f);
  return std::vector<float>(s.begin(), s.end());
}

}  // namespace ngf::field::testing

#endif  // NGF_TESTS_ENGINE_FIELD_FIELD_TEST_UTIL_H_
