#include "ngf/render/volume.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "ngf/core/random.h"
#include "ngf/reference/gradient_checker.h"
#include "ngf/render/losses.h"
#include "testing/isa.h"

namespace ngf::render {
namespace {

struct RayCase {
  std::vector<float> t, s, rgb, g;
  float beta = 10;
  float spacing = 0;  // RenderRay's spacing_unit
};

// Ascending samples 1 cm apart, jittered by up to ±`jitter` cm.
RayCase MakeRay(uint64_t seed, int n = 40, float jitter = 0) {
  Rng rng(seed);
  RayCase r;
  for (int i = 0; i < n; ++i) {
    r.t.push_back(0.3f + 0.01f * (i + jitter * (2 * rng.UniformF() - 1)));
    // A surface crossing near the middle of the ray.
    r.s.push_back(std::tanh((0.5f - r.t.back()) / 0.04f) +
                  0.05f * static_cast<float>(rng.Normal()));
    for (int c = 0; c < 3; ++c) r.rgb.push_back(rng.UniformF());
    r.g.push_back(rng.UniformF());
  }
  r.beta = 8.0f + 4.0f * rng.UniformF();
  return r;
}

// A scalar loss of the rendered values with fixed random coefficients.
double Loss(const RayCase& r, const RayRenderGrad& k) {
  std::vector<float> w(r.t.size());
  const RayRender out = RenderRay(r.t, r.s, r.rgb, r.g, r.beta, r.spacing, absl::MakeSpan(w));
  double l = k.depth * out.depth + k.graspness * out.graspness;
  for (int c = 0; c < 3; ++c) l += k.rgb[c] * out.rgb[c];
  return l;
}

// The header's formulas in double, one sample at a time (the reference of the
// vectorised RenderRay).
std::vector<double> ReferenceWeights(const RayCase& r) {
  const size_t n = r.t.size();
  std::vector<double> w(n);
  double T = 1;
  for (size_t i = 0; i < n; ++i) {
    double delta = 1;
    if (r.spacing > 0 && n > 1) {
      const double d = i == 0       ? double(r.t[1]) - r.t[0]
                       : i + 1 == n ? double(r.t[i]) - r.t[i - 1]
                                    : 0.5 * (double(r.t[i + 1]) - r.t[i - 1]);
      delta = std::max(d, 0.0) / r.spacing;
    }
    const double sigma = r.beta / (1 + std::exp(r.beta * double(r.s[i])));
    const double alpha = 1 - std::exp(-sigma * delta);
    w[i] = alpha * T;
    T *= 1 - alpha + 1e-10;
  }
  return w;
}

class VolumeRenderTest : public ::ngf::testing::IsaTest {};

TEST_P(VolumeRenderTest, WeightsEqualTheScalarDoubleReference) {
  for (int n : {1, 2, 40, 64, 65, 300}) {
    for (float spacing : {0.0f, 0.04f}) {
      SCOPED_TRACE(::testing::Message() << "n=" << n << " spacing=" << spacing);
      RayCase r = MakeRay(n, n, 0.4f);
      r.spacing = spacing;
      r.s[0] = 40.0f;  // exp(β·s) overflows to inf: σ = 0, α = 0
      std::vector<float> w(n);
      const RayRender out = RenderRay(r.t, r.s, {}, {}, r.beta, r.spacing, absl::MakeSpan(w));
      const std::vector<double> ref = ReferenceWeights(r);
      double sum = 0;
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(w[i], ref[i], 2e-6) << "sample " << i;
        sum += ref[i];
      }
      EXPECT_EQ(w[0], 0.0f);
      EXPECT_NEAR(out.weight_sum, sum, 1e-5);
    }
  }
}

TEST_P(VolumeRenderTest, WeightsAreATerminationDistribution) {
  const RayCase r = MakeRay(1);
  std::vector<float> w(r.t.size());
  const RayRender out = RenderRay(r.t, r.s, {}, {}, r.beta, 0, absl::MakeSpan(w));
  EXPECT_GT(out.weight_sum, 0.9f);
  EXPECT_LE(out.weight_sum, 1.0f + 1e-5f);
  // The surface at t = 0.5 dominates the depth.
  EXPECT_NEAR(out.depth / out.weight_sum, 0.5f, 0.03f);
}

// A linear TSDF s = (0.5 − t)/τ at β = 10, sampled every 2 mm: ESLAM's α
// (unit spacing) stops the ray ≈ τ·ln(β)/β ≈ 9 mm in front of the surface;
// the spacing-aware α (δ in units of τ) makes the termination density the
// logistic one centred on it, so the depth is within 1 mm.
TEST_P(VolumeRenderTest, SpacingAwareAlphaIsUnbiasedOnALinearSdf) {
  const float tau = 0.04f, beta = 10;
  std::vector<float> t, s;
  for (float z = 0.30f; z < 0.70f; z += 0.002f) {
    t.push_back(z);
    s.push_back(std::clamp((0.5f - z) / tau, -1.0f, 1.0f));
  }
  std::vector<float> w(t.size());
  const RayRender eslam = RenderRay(t, s, {}, {}, beta, 0, absl::MakeSpan(w));
  const RayRender spaced = RenderRay(t, s, {}, {}, beta, tau, absl::MakeSpan(w));
  EXPECT_LT(eslam.depth / eslam.weight_sum, 0.5f - 0.006f);
  EXPECT_NEAR(spaced.depth / spaced.weight_sum, 0.5f, 0.001f);
  EXPECT_GT(spaced.weight_sum, 0.99f);
}

// With samples exactly one spacing unit apart, both α agree.
TEST_P(VolumeRenderTest, SpacingAwareAlphaAtUnitSpacingIsEslam) {
  RayCase r = MakeRay(7);
  std::vector<float> w0(r.t.size()), w1(r.t.size());
  RenderRay(r.t, r.s, {}, {}, r.beta, 0, absl::MakeSpan(w0));
  RenderRay(r.t, r.s, {}, {}, r.beta, 0.01f, absl::MakeSpan(w1));
  for (size_t i = 0; i < r.t.size(); ++i) EXPECT_NEAR(w0[i], w1[i], 1e-4f) << i;
}

TEST_P(VolumeRenderTest, BackwardMatchesFiniteDifferences) {
  for (uint64_t seed : {2, 3, 4, 12, 13, 14}) {
    // Seeds ≥ 10: jittered samples and the spacing-aware α; 14: a ray longer than
    // kMaxRaySamples (the backward's heap buffers).
    RayCase r = MakeRay(seed, seed == 14 ? kMaxRaySamples + 44 : 40, seed >= 10 ? 0.4f : 0.0f);
    if (seed >= 10) r.spacing = 0.04f;
    RayRenderGrad k;
    k.depth = 0.7f;
    k.rgb[0] = -0.3f;
    k.rgb[1] = 0.5f;
    k.rgb[2] = 0.2f;
    k.graspness = -1.1f;
    std::vector<float> w(r.t.size()), ds(r.t.size()), drgb(3 * r.t.size()), dg(r.t.size());
    RenderRay(r.t, r.s, r.rgb, r.g, r.beta, r.spacing, absl::MakeSpan(w));
    const float dbeta =
        RenderRayBackward(r.t, r.s, r.rgb, r.g, r.beta, r.spacing, w, k, absl::MakeSpan(ds),
                          absl::MakeSpan(drgb), absl::MakeSpan(dg));
    auto loss = [&] { return Loss(r, k); };
    reference::GradientChecker sdf_beta(loss, {.step = 1e-3, .abs_tol = 2e-3, .rel_tol = 2e-2});
    reference::GradientChecker values(loss, {.step = 1e-3, .abs_tol = 1e-3});
    for (size_t i = 0; i < r.t.size(); ++i) {
      sdf_beta.Check(&r.s[i], ds[i], absl::StrCat("sdf ", i));
      values.Check(&r.g[i], dg[i], absl::StrCat("grasp ", i));
      values.Check(&r.rgb[3 * i + 1], drgb[3 * i + 1], absl::StrCat("rgb ", i));
    }
    sdf_beta.Check(&r.beta, dbeta, "beta");
    EXPECT_TRUE(sdf_beta.status().ok()) << "seed " << seed << ": " << sdf_beta.status();
    EXPECT_TRUE(values.status().ok()) << "seed " << seed << ": " << values.status();
  }
}

TEST(LossTest, SdfLossGradientsMatchFiniteDifferences) {
  RayCase r = MakeRay(5);
  const float D = 0.5f, tau = 0.04f;
  LossCounts counts;
  counts.AddSamples(r.t, D, tau);
  ASSERT_GT(counts.free_space, 0u);
  ASSERT_GT(counts.center, 0u);
  ASSERT_GT(counts.tail, 0u);
  const LossWeights w;
  auto total = [&]() {
    LossTerms terms;
    std::vector<float> d(r.t.size(), 0.0f);
    AccumulateSdfLoss(r.t, r.s, D, tau, counts, w, &terms, absl::MakeSpan(d));
    return terms.Total(w);
  };
  std::vector<float> d(r.t.size(), 0.0f);
  LossTerms terms;
  AccumulateSdfLoss(r.t, r.s, D, tau, counts, w, &terms, absl::MakeSpan(d));
  reference::GradientChecker check(total, {.step = 1e-3, .abs_tol = 1e-3, .rel_tol = 1e-2});
  for (size_t i = 0; i < r.t.size(); ++i) check.Check(&r.s[i], d[i], absl::StrCat("sample ", i));
  EXPECT_TRUE(check.status().ok()) << check.status();
  // Behind the surface band nothing is penalised; a ray without depth adds nothing.
  EXPECT_EQ(ClassifySample(D + 2 * tau, D, tau), SampleKind::kNone);
  LossTerms none;
  std::vector<float> dn(r.t.size(), 0.0f);
  AccumulateSdfLoss(r.t, r.s, 0.0f, tau, counts, w, &none, absl::MakeSpan(dn));
  EXPECT_EQ(none.Total(w), 0.0);
}

TEST(LossTest, SquaredErrorGradient) {
  double term = 0;
  const float g = SquaredErrorGrad(0.7f, 0.5f, 4, 0.1f, &term);
  EXPECT_NEAR(term, 0.04 / 4, 1e-7);
  EXPECT_NEAR(g, 2 * 0.1 * 0.2 / 4, 1e-7);
}

NGF_INSTANTIATE_PER_ISA(VolumeRenderTest);

}  // namespace
}  // namespace ngf::render
