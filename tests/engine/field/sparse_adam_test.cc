#include "ngf/field/sparse_adam.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "field_test_util.h"
#include "ngf/reference/field_optim.h"
#include "testing/isa.h"

namespace ngf::field {
namespace {

using reference::DenseAdamReference;

using testing::BitEqual;
using testing::MakeField;
using testing::RandomPoints;
using testing::RandomVector;
using testing::SmallConfig;

// Gradients of all heads for a fixed point set with random output gradients.
void Grads(const NeuralGraspnessField& field, const std::vector<Vec3f>& pts, Rng& rng,
           FieldGradients* out) {
  const size_t n = pts.size();
  const std::vector<float> gs = RandomVector(rng, n), gc = RandomVector(rng, 3 * n),
                           gg = RandomVector(rng, n);
  BatchContext ctx(field, 1);
  ASSERT_TRUE(BackwardBatch(field, pts, kAllHeads, {gs, gc, gg}, &ctx, out).ok());
  out->beta_grad() = static_cast<float>(rng.Uniform(-1, 1));
}

class SparseAdamIsaTest : public ::ngf::testing::IsaTest {};

// The per-element update against the textbook formula in double.
TEST_P(SparseAdamIsaTest, UpdateFollowsTheAdamFormula) {
  NeuralGraspnessField field = MakeField(SmallConfig());
  AdamOptions o;
  o.lr = {0, 0, 0, 0.01f, 0};
  SparseAdam adam = *SparseAdam::Create(field, o);
  FieldGradients g(field);
  double p = field.beta(), m = 0, v = 0;
  const double grads[] = {0.5, -2.0, 0.25, 1e-3};
  for (int t = 1; t <= 4; ++t) {
    g.beta_grad() = static_cast<float>(grads[t - 1]);
    adam.Step(g, &field);
    m = 0.9 * m + 0.1 * grads[t - 1];
    v = 0.999 * v + 0.001 * grads[t - 1] * grads[t - 1];
    const double mh = m / (1 - std::pow(0.9, t)), vh = v / (1 - std::pow(0.999, t));
    p -= 0.01 * mh / (std::sqrt(vh) + 1e-8);
    EXPECT_NEAR(field.beta(), p, 1e-6 * std::abs(p)) << "step " << t;
    EXPECT_EQ(adam.step(kDecodersGroup), t);
  }
  EXPECT_EQ(adam.step(kGeometryPlanesGroup), 0);
}

// On a fixed point set every touched texel is touched at every step: sparse == dense, bit for
// bit, on everything (untouched texels keep zero moments, so dense leaves them alone too).
TEST_P(SparseAdamIsaTest, EqualsDenseOnParametersTouchedEveryStep) {
  NeuralGraspnessField fs = MakeField(SmallConfig(0.1f));
  NeuralGraspnessField fd = MakeField(SmallConfig(0.1f));
  Rng prng(3);
  const std::vector<Vec3f> pts = RandomPoints(prng, 700, fs.bounds_W());
  AdamOptions o;
  o.lr = {0.005f, 0.004f, 0.003f, 0.002f, 0.001f};
  SparseAdam sparse = *SparseAdam::Create(fs, o);
  DenseAdamReference dense(fd, o);
  for (int step = 0; step < 5; ++step) {
    FieldGradients gs(fs), gd(fd);
    Rng r1(50 + step), r2(50 + step);
    Grads(fs, pts, r1, &gs);
    Grads(fd, pts, r2, &gd);
    sparse.Step(gs, &fs);
    dense.Step(gd, &fd);
  }
  for (int b = 0; b < kNumBranches; ++b) {
    EXPECT_TRUE(BitEqual(fs.planes(b).data(), fd.planes(b).data())) << BranchName(b);
    EXPECT_TRUE(BitEqual(fs.decoder(b).params(), fd.decoder(b).params())) << BranchName(b);
    EXPECT_TRUE(BitEqual(sparse.state().plane_m(b), dense.state().plane_m(b)));
    EXPECT_TRUE(BitEqual(sparse.state().plane_v(b), dense.state().plane_v(b)));
  }
  EXPECT_EQ(fs.beta(), fd.beta());
  // And the parameters did move.
  const NeuralGraspnessField init = MakeField(SmallConfig(0.1f));
  for (int b = 0; b < kNumBranches; ++b) {
    EXPECT_FALSE(BitEqual(fs.planes(b).data(), init.planes(b).data()));
    EXPECT_FALSE(BitEqual(fs.decoder(b).params(), init.decoder(b).params()));
  }
}

// Step 1 on points A, step 2 on points B: texels touched only in step 1 keep their step-1
// values bit for bit under SparseAdam (dense Adam keeps moving them by momentum), never-touched
// texels keep their initial values, and the texels of step 2 match dense Adam.
TEST_P(SparseAdamIsaTest, UntouchedTexelsStayBitIdentical) {
  NeuralGraspnessField fs = MakeField(SmallConfig(0.1f));
  NeuralGraspnessField fd = MakeField(SmallConfig(0.1f));
  const NeuralGraspnessField init = MakeField(SmallConfig(0.1f));
  const Bounds3f& box = fs.bounds_W();
  Rng prng(8);
  // A: the low-x half, B: the high-x half (they share no fine texels).
  Bounds3f a_box = box, b_box = box;
  a_box.max.x() = -0.1f;
  b_box.min.x() = 0.15f;
  const std::vector<Vec3f> a = RandomPoints(prng, 200, a_box, 0.0);
  const std::vector<Vec3f> b = RandomPoints(prng, 200, b_box, 0.0);
  SparseAdam sparse = *SparseAdam::Create(fs);
  DenseAdamReference dense(fd, AdamOptions());

  FieldGradients g1s(fs), g1d(fd);
  Rng r1(1), r1d(1);
  Grads(fs, a, r1, &g1s);
  Grads(fd, a, r1d, &g1d);
  sparse.Step(g1s, &fs);
  dense.Step(g1d, &fd);
  const NeuralGraspnessField after1 = fs;  // copy

  FieldGradients g2s(fs), g2d(fd);
  Rng r2(2), r2d(2);
  Grads(fs, b, r2, &g2s);
  Grads(fd, b, r2d, &g2d);
  sparse.Step(g2s, &fs);
  dense.Step(g2d, &fd);

  for (int br = 0; br < kNumBranches; ++br) {
    const FeaturePlanes& planes = fs.planes(br);
    int only1 = 0, never = 0, in2 = 0, dense_moved = 0;
    for (uint32_t t = 0; t < planes.num_texels(); ++t) {
      const bool t1 = g1s.touched(br, t), t2 = g2s.touched(br, t);
      const absl::Span<const float> s = absl::MakeConstSpan(planes.texel(t), kChannels);
      const absl::Span<const float> d = absl::MakeConstSpan(fd.planes(br).texel(t), kChannels);
      if (t2) {
        ++in2;
        ASSERT_TRUE(BitEqual(s, d)) << "texel " << t;
      } else if (t1) {
        ++only1;
        ASSERT_TRUE(BitEqual(s, absl::MakeConstSpan(after1.planes(br).texel(t), kChannels)));
        dense_moved += !BitEqual(s, d);
      } else {
        ++never;
        ASSERT_TRUE(BitEqual(s, absl::MakeConstSpan(init.planes(br).texel(t), kChannels)));
      }
    }
    EXPECT_GT(only1, 100) << BranchName(br);
    EXPECT_GT(never, 100) << BranchName(br);
    EXPECT_GT(in2, 100) << BranchName(br);
    EXPECT_GT(dense_moved, only1 / 2) << BranchName(br);  // the test can tell the difference
  }
}

// The planes and moments of branch b are the same in the two fields / optimisers (== rather than
// memcmp for the moments: one may hold −0 where the other holds +0 (Reduce adds 0 + g where
// StepAndClear copies g), which never changes a parameter).
::testing::AssertionResult SamePlanesAndMoments(const NeuralGraspnessField& fa,
                                                const SparseAdam& aa,
                                                const NeuralGraspnessField& fb,
                                                const SparseAdam& ab, int b) {
  if (!BitEqual(fa.planes(b).data(), fb.planes(b).data())) {
    return ::testing::AssertionFailure() << "planes differ";
  }
  for (auto [x, y] : {std::pair(aa.state().plane_m(b), ab.state().plane_m(b)),
                      std::pair(aa.state().plane_v(b), ab.state().plane_v(b))}) {
    if (!std::equal(x.begin(), x.end(), y.begin(), y.end())) {
      return ::testing::AssertionFailure() << "moments differ";
    }
  }
  return ::testing::AssertionSuccess();
}

// One step both ways: fa/aa from the parts `pa` reduced into `total` (cleared first) + Step,
// fb/ab from the parts `pb` through StepAndClear.
void StepBothWays(std::vector<FieldGradients>& pa, std::vector<FieldGradients>& pb,
                  FieldGradients* total, NeuralGraspnessField* fa, SparseAdam* aa,
                  NeuralGraspnessField* fb, SparseAdam* ab) {
  std::vector<FieldGradients*> qa, qb;
  for (size_t t = 0; t < pa.size(); ++t) {
    qa.push_back(&pa[t]);
    qb.push_back(&pb[t]);
  }
  total->Clear();
  Reduce(absl::MakeSpan(qa), total);
  aa->Step(*total, fa);
  ab->StepAndClear(absl::MakeSpan(qb), fb);
}

// The fused StepAndClear against Reduce into a total + Step: identical parameters and moments
// over several steps, with parts that touch different texels, a part without graspness
// gradients, and a phase with frozen groups; the parts end cleared.
TEST_P(SparseAdamIsaTest, StepAndClearEqualsReduceThenStep) {
  NeuralGraspnessField fa = MakeField(SmallConfig(0.1f));
  NeuralGraspnessField fb = MakeField(SmallConfig(0.1f));
  SparseAdam aa = *SparseAdam::Create(fa), ab = *SparseAdam::Create(fb);
  std::vector<FieldGradients> pa, pb;
  for (int t = 0; t < 3; ++t) {
    pa.emplace_back(fa);
    pb.emplace_back(fb);
  }
  FieldGradients total(fa);
  FieldWorkspace ws;
  Rng rng(41);
  for (int step = 0; step < 6; ++step) {
    if (step == 3) {  // phase B: only the graspness groups train
      for (SparseAdam* a : {&aa, &ab}) {
        ASSERT_TRUE(a->set_lr(kGeometryPlanesGroup, 0).ok());
        ASSERT_TRUE(a->set_lr(kAppearancePlanesGroup, 0).ok());
        ASSERT_TRUE(a->set_lr(kDecodersGroup, 0).ok());
      }
    }
    for (int t = 0; t < 3; ++t) {
      const std::vector<Vec3f> pts = RandomPoints(rng, 50 + 20 * t, fa.bounds_W());
      const std::vector<float> gs = RandomVector(rng, pts.size()),
                               gc = RandomVector(rng, 3 * pts.size()),
                               gg = RandomVector(rng, pts.size());
      const HeadMask heads = t == 1 ? (kGeometry | kColor) : kAllHeads;
      fa.Forward(pts, heads, ws, {});
      fa.Backward(ws, {gs, gc, gg}, &pa[t]);
      fb.Forward(pts, heads, ws, {});
      fb.Backward(ws, {gs, gc, gg}, &pb[t]);
      pa[t].beta_grad() = pb[t].beta_grad() = static_cast<float>(rng.Uniform(-1, 1));
    }
    StepBothWays(pa, pb, &total, &fa, &aa, &fb, &ab);
    for (int b = 0; b < kNumBranches; ++b) {
      SCOPED_TRACE(::testing::Message() << "step " << step << " " << BranchName(b));
      ASSERT_TRUE(SamePlanesAndMoments(fa, aa, fb, ab, b));
      ASSERT_TRUE(BitEqual(fa.decoder(b).params(), fb.decoder(b).params()));
      for (const FieldGradients& g : pb) {
        EXPECT_TRUE(g.touched_texels(b).empty());
        for (float v : g.decoder_grad(b)) ASSERT_EQ(v, 0.0f);
      }
    }
    ASSERT_EQ(fa.beta(), fb.beta());
    for (const FieldGradients& g : pb) EXPECT_EQ(g.beta_grad(), 0.0f);
    for (int g = 0; g < kNumParamGroups; ++g) EXPECT_EQ(aa.step(g), ab.step(g));
  }
  EXPECT_EQ(aa.step(kGeometryPlanesGroup), 3);
  EXPECT_EQ(aa.step(kGraspnessPlanesGroup), 6);
}

// The same on the GraspNet-size field (≈ 74 k texels per set): StepAndClear scans the stamps
// in parallel texel ranges and 2048-texel chunks, so texels at those borders and at the set's
// end are touched directly, by some parts and not others.
TEST_P(SparseAdamIsaTest, StepAndClearEqualsReduceThenStepAcrossChunkBorders) {
  NeuralGraspnessField fa = MakeField(FieldConfig());
  NeuralGraspnessField fb = fa;
  SparseAdam aa = *SparseAdam::Create(fa), ab = *SparseAdam::Create(fb);
  Rng rng(43);
  for (int step = 0; step < 3; ++step) {
    std::vector<FieldGradients> pa, pb;
    for (int t = 0; t < 3; ++t) {
      pa.emplace_back(fa);
      pb.emplace_back(fb);
    }
    for (int b = 0; b < kNumBranches; ++b) {
      const uint32_t n = fa.planes(b).num_texels();
      std::vector<uint32_t> texels = {0,    15,   16,   2047, 2048,   2049,   4095,
                                      4096, 4097, 8191, 8192, n - 17, n - 16, n - 1};
      for (int r = 0; r < 200; ++r) texels.push_back(static_cast<uint32_t>(rng.UniformInt(n)));
      for (uint32_t t : texels) {
        for (int part = 0; part < 3; ++part) {
          if (rng.Uniform() < 0.4) continue;
          float* ga = pa[part].TouchTexel(b, t);
          float* gb = pb[part].TouchTexel(b, t);
          for (int c = 0; c < kChannels; ++c) {
            const float g = static_cast<float>(rng.Uniform(-1, 1));
            ga[c] += g;
            gb[c] += g;
          }
        }
      }
    }
    FieldGradients total(fa);
    StepBothWays(pa, pb, &total, &fa, &aa, &fb, &ab);
    for (int b = 0; b < kNumBranches; ++b) {
      SCOPED_TRACE(::testing::Message() << "step " << step << " " << BranchName(b));
      ASSERT_TRUE(SamePlanesAndMoments(fa, aa, fb, ab, b));
      for (const FieldGradients& g : pb) EXPECT_TRUE(g.touched_texels(b).empty());
    }
  }
}

// lr = 0 freezes a group: parameters, moments and step counter untouched, although the
// gradients are non-zero.
TEST_P(SparseAdamIsaTest, FrozenGroupsAreUnchanged) {
  NeuralGraspnessField field = MakeField(SmallConfig(0.1f));
  const NeuralGraspnessField init = field;
  Rng prng(4);
  const std::vector<Vec3f> pts = RandomPoints(prng, 300, field.bounds_W());
  AdamOptions o;
  o.lr[kGraspnessPlanesGroup] = 0;  // phase A: graspness frozen
  o.lr[kGraspDecoderGroup] = 0;
  SparseAdam adam = *SparseAdam::Create(field, o);
  for (int step = 0; step < 3; ++step) {
    FieldGradients g(field);
    Rng r(step);
    Grads(field, pts, r, &g);
    ASSERT_FALSE(g.touched_texels(kGraspnessBranch).empty());
    adam.Step(g, &field);
  }
  EXPECT_TRUE(
      BitEqual(field.planes(kGraspnessBranch).data(), init.planes(kGraspnessBranch).data()));
  EXPECT_TRUE(
      BitEqual(field.decoder(kGraspnessBranch).params(), init.decoder(kGraspnessBranch).params()));
  for (float v : adam.state().plane_m(kGraspnessBranch)) ASSERT_EQ(v, 0.0f);
  for (float v : adam.state().decoder_v(kGraspnessBranch)) ASSERT_EQ(v, 0.0f);
  EXPECT_EQ(adam.step(kGraspnessPlanesGroup), 0);
  EXPECT_EQ(adam.step(kGraspDecoderGroup), 0);
  EXPECT_EQ(adam.step(kGeometryPlanesGroup), 3);
  EXPECT_FALSE(BitEqual(field.planes(kGeometryBranch).data(), init.planes(kGeometryBranch).data()));
  EXPECT_NE(field.beta(), init.beta());

  // Phase B: swap, geometry + colour + β frozen, graspness trains with its own step count.
  ASSERT_TRUE(adam.set_lr(kGraspnessPlanesGroup, 0.005f).ok());
  ASSERT_TRUE(adam.set_lr(kGraspDecoderGroup, 0.001f).ok());
  for (int g : {kGeometryPlanesGroup, kAppearancePlanesGroup, kDecodersGroup}) {
    ASSERT_TRUE(adam.set_lr(g, 0).ok());
  }
  const NeuralGraspnessField before_b = field;
  FieldGradients g(field);
  Rng r(9);
  Grads(field, pts, r, &g);
  adam.Step(g, &field);
  EXPECT_EQ(adam.step(kGraspnessPlanesGroup), 1);
  EXPECT_EQ(adam.step(kGeometryPlanesGroup), 3);
  EXPECT_TRUE(
      BitEqual(field.planes(kGeometryBranch).data(), before_b.planes(kGeometryBranch).data()));
  EXPECT_TRUE(BitEqual(field.decoder(kAppearanceBranch).params(),
                       before_b.decoder(kAppearanceBranch).params()));
  EXPECT_EQ(field.beta(), before_b.beta());
  EXPECT_FALSE(
      BitEqual(field.planes(kGraspnessBranch).data(), init.planes(kGraspnessBranch).data()));
}

TEST(SparseAdamTest, OptionErrorsNameTheField) {
  const NeuralGraspnessField field = MakeField(SmallConfig());
  AdamOptions o;
  o.lr[kDecodersGroup] = -1;
  const absl::StatusOr<SparseAdam> a = SparseAdam::Create(field, o);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("lr[decoders]=-1"), absl::string_view::npos) << a.status();
  o = AdamOptions();
  o.beta2 = 1.0f;
  EXPECT_NE(SparseAdam::Create(field, o).status().message().find("beta2=1"),
            absl::string_view::npos);
  SparseAdam ok = *SparseAdam::Create(field);
  EXPECT_FALSE(ok.set_lr(7, 0.1f).ok());
  EXPECT_FALSE(ok.set_lr(kGeometryPlanesGroup, NAN).ok());
}

TEST(SparseAdamTest, ResetZeroesState) {
  NeuralGraspnessField field = MakeField(SmallConfig());
  SparseAdam adam = *SparseAdam::Create(field);
  Rng prng(4);
  FieldGradients g(field);
  Grads(field, RandomPoints(prng, 100, field.bounds_W()), prng, &g);
  adam.Step(g, &field);
  EXPECT_EQ(adam.step(kDecodersGroup), 1);
  adam.Reset();
  for (int k = 0; k < kNumParamGroups; ++k) EXPECT_EQ(adam.step(k), 0);
  for (int b = 0; b < kNumBranches; ++b) {
    for (float v : adam.state().plane_m(b)) ASSERT_EQ(v, 0.0f);
    for (float v : adam.state().decoder_v(b)) ASSERT_EQ(v, 0.0f);
  }
}

NGF_INSTANTIATE_PER_ISA(SparseAdamIsaTest);

}  // namespace
}  // namespace ngf::field
