// The fast path (tiles, Eigen GEMMs, TBB) against the scalar double-precision reference, its own
// finite differences, thread/slot invariance and determinism.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <tuple>
#include <vector>

#include "absl/strings/str_cat.h"
#include "field_test_util.h"
#include "ngf/field/field.h"
#include "ngf/field/sparse_adam.h"
#include "ngf/reference/field_optim.h"
#include "ngf/reference/gradient_checker.h"
#include "ngf/reference/reference_field.h"
#include "testing/isa.h"

namespace ngf::field {
namespace {

using reference::ReduceReference;
using reference::ReferenceField;

using testing::AllClose;
using testing::BitEqual;
using testing::DensePlaneGrad;
using testing::MakeField;
using testing::RandomPoints;
using testing::RandomVector;
using testing::SmallConfig;

// Outputs and dL/doutputs of n samples.
struct Batch {
  std::vector<Vec3f> points;
  std::vector<float> sdf, rgb, grasp;     // outputs
  std::vector<float> gsdf, grgb, ggrasp;  // gradients
  explicit Batch(Rng& rng, int n, const Bounds3f& box, double outside = 0.25)
      : points(RandomPoints(rng, n, box, outside)),
        sdf(n),
        rgb(3 * n),
        grasp(n),
        gsdf(RandomVector(rng, n)),
        grgb(RandomVector(rng, 3 * n)),
        ggrasp(RandomVector(rng, n)) {}
  FieldOutputs outputs() {
    return {absl::MakeSpan(sdf), absl::MakeSpan(rgb), absl::MakeSpan(grasp)};
  }
  FieldOutputGrads grads() const { return {gsdf, grgb, ggrasp}; }
};

struct RefResult {
  std::vector<double> sdf, rgb, grasp;
  ReferenceField::Gradients grads;
};

RefResult RunReference(const ReferenceField& ref, const Batch& batch, HeadMask heads) {
  RefResult r{{}, {}, {}, ReferenceField::Gradients(ref)};
  for (size_t i = 0; i < batch.points.size(); ++i) {
    const Vec3d p = batch.points[i].cast<double>();
    const ReferenceField::Output o = ref.Forward(p, heads);
    r.sdf.push_back(o.sdf);
    r.rgb.insert(r.rgb.end(), o.rgb.begin(), o.rgb.end());
    r.grasp.push_back(o.grasp);
    ReferenceField::OutputGrad g;
    g.sdf = batch.gsdf[i];
    for (int k = 0; k < 3; ++k) g.rgb[k] = batch.grgb[3 * i + k];
    g.grasp = batch.ggrasp[i];
    ref.Backward(p, heads, g, &r.grads);
  }
  return r;
}

// Relative tolerance of fast (float) vs reference (double): float rounding through 24-term
// bilinear sums, three small GEMMs and accumulation over ≤ 1000 samples stays near 1e-6.
constexpr double kRtol = 1e-5;

void ExpectMatchesReference(const NeuralGraspnessField& field, Batch& batch, HeadMask heads,
                            const FieldGradients& grads) {
  const ReferenceField ref(field);
  const RefResult r = RunReference(ref, batch, heads);
  if (heads & kGeometry) {
    EXPECT_TRUE(AllClose(batch.sdf, r.sdf, kRtol, "sdf"));
  }
  if (heads & kColor) {
    EXPECT_TRUE(AllClose(batch.rgb, r.rgb, kRtol, "rgb"));
  }
  if (heads & kGraspness) {
    EXPECT_TRUE(AllClose(batch.grasp, r.grasp, kRtol, "grasp"));
  }
  for (int b = 0; b < kNumBranches; ++b) {
    EXPECT_TRUE(AllClose(DensePlaneGrad(grads, b), r.grads.planes[b], kRtol,
                         std::string(BranchName(b)) + " plane grads"));
    EXPECT_TRUE(AllClose(grads.decoder_grad(b), r.grads.decoders[b], kRtol,
                         std::string(BranchName(b)) + " decoder grads"));
  }
}

class FastVsReferenceTest : public ::testing::TestWithParam<std::tuple<Isa, int>> {};

// Batches whose sizes are not multiples of the tile, through ForwardBatch / BackwardBatch.
TEST_P(FastVsReferenceTest, BatchOutputsAndGradientsMatch) {
  const ScopedIsa isa(std::get<0>(GetParam()));
  ASSERT_TRUE(isa.status().ok()) << isa.status();
  const int n = std::get<1>(GetParam());
  for (float init_std : {0.01f, 0.5f}) {
    const NeuralGraspnessField field = MakeField(SmallConfig(init_std));
    Rng rng(100 + n);
    Batch batch(rng, n, field.bounds_W());
    BatchContext ctx(field, 3);
    ASSERT_TRUE(ForwardBatch(field, batch.points, kAllHeads, batch.outputs(), &ctx).ok());
    FieldGradients grads(field);
    ASSERT_TRUE(BackwardBatch(field, batch.points, kAllHeads, batch.grads(), &ctx, &grads).ok());
    SCOPED_TRACE(::testing::Message() << "n=" << n << " init_std=" << init_std);
    ExpectMatchesReference(field, batch, kAllHeads, grads);
  }
}

// Sizes around the dense layers' register blocks (2, 4, 8 samples by ISA) and the tile (128).
INSTANTIATE_TEST_SUITE_P(Sizes, FastVsReferenceTest,
                         ::testing::Combine(::testing::ValuesIn(RunnableIsas()),
                                            ::testing::Values(1, 5, 8, 13, 127, 128, 129, 301,
                                                              1000)),
                         [](const auto& info) {
                           return absl::StrCat(IsaName(std::get<0>(info.param)), "_",
                                               std::get<1>(info.param));
                         });

class FastVsReferencePerIsaTest : public ::ngf::testing::IsaTest {};

// The tile interface directly, on default (GraspNet) shapes, one head at a time.
TEST_P(FastVsReferencePerIsaTest, TilesOnGraspNetShapesPerHead) {
  const NeuralGraspnessField field = MakeField(FieldConfig());
  FieldWorkspace ws;
  for (int b = 0; b < kNumBranches; ++b) {
    const HeadMask head = 1u << b;
    Rng rng(7 + b);
    Batch batch(rng, 77, field.bounds_W());
    FieldGradients grads(field);
    field.Forward(batch.points, head, ws, batch.outputs());
    EXPECT_EQ(ws.size(), 77);
    EXPECT_EQ(ws.heads(), head);
    field.Backward(ws, batch.grads(), &grads);
    SCOPED_TRACE(BranchName(b));
    ExpectMatchesReference(field, batch, head, grads);
    for (int o = 0; o < kNumBranches; ++o) {
      if (o != b) {
        EXPECT_TRUE(grads.touched_texels(o).empty());
      }
    }
  }
}

class FieldForwardIsaTest : public ::ngf::testing::IsaTest {};

TEST_P(FieldForwardIsaTest, OnlyRequestedHeadsAndSpansAreWritten) {
  const NeuralGraspnessField field = MakeField(SmallConfig());
  FieldWorkspace ws;
  Rng rng(5);
  Batch batch(rng, 40, field.bounds_W());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::fill(batch.sdf.begin(), batch.sdf.end(), nan);
  std::fill(batch.rgb.begin(), batch.rgb.end(), nan);
  std::fill(batch.grasp.begin(), batch.grasp.end(), nan);
  field.Forward(batch.points, kColor | kGraspness, ws,
                {{}, absl::MakeSpan(batch.rgb), absl::MakeSpan(batch.grasp)});
  for (float v : batch.sdf) EXPECT_TRUE(std::isnan(v));
  for (float v : batch.rgb) EXPECT_TRUE(v > 0 && v < 1);
  for (float v : batch.grasp) EXPECT_TRUE(std::isfinite(v));
  // Backward with no rgb gradient leaves the appearance branch alone.
  FieldGradients grads(field);
  field.Backward(ws, {{}, {}, batch.ggrasp}, &grads);
  EXPECT_TRUE(grads.touched_texels(kAppearanceBranch).empty());
  EXPECT_FALSE(grads.touched_texels(kGraspnessBranch).empty());
  for (float v : grads.decoder_grad(kAppearanceBranch)) EXPECT_EQ(v, 0.0f);
  // Empty tile.
  field.Forward({}, kAllHeads, ws, {});
  field.Backward(ws, batch.grads(), &grads);
  EXPECT_EQ(ws.size(), 0);
}

TEST(FieldForwardTest, BatchSizeErrorsNameTheSpan) {
  const NeuralGraspnessField field = MakeField(SmallConfig());
  BatchContext ctx(field, 1);
  std::vector<Vec3f> pts(10, Vec3f::Zero());
  std::vector<float> rgb(20);
  const absl::Status s = ForwardBatch(field, pts, kColor, {{}, absl::MakeSpan(rgb), {}}, &ctx);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("rgb span has 20 floats for 10 points"), absl::string_view::npos)
      << s.message();
}

class FieldClampTest : public ::ngf::testing::IsaTest {};

// Points outside the box: clamped features, gradients only on border texels (fast path).
TEST_P(FieldClampTest, OutsidePointsReadAndWriteBorderTexels) {
  const NeuralGraspnessField field = MakeField(SmallConfig(0.5f));
  const Bounds3f& box = field.bounds_W();
  FieldWorkspace ws;
  std::vector<Vec3f> out = {{box.max.x() + 0.3f, 0.01f, 0.02f},
                            {-0.1f, box.min.y() - 1.0f, 0.1f},
                            {0.1f, 0.05f, box.max.z() + 0.05f}};
  std::vector<Vec3f> clamped = out;
  for (Vec3f& p : clamped) p = p.cwiseMax(box.min).cwiseMin(box.max);
  std::vector<float> a(3), b(3);
  field.Forward(out, kGeometry, ws, {absl::MakeSpan(a), {}, {}});
  field.Forward(clamped, kGeometry, ws, {absl::MakeSpan(b), {}, {}});
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], 1e-6f);
  // The first point (x beyond max): on xy and xz planes only the last column gets non-zero
  // gradients.
  FieldGradients grads(field);
  field.Forward(absl::MakeSpan(out).subspan(0, 1), kGeometry, ws, {});
  const std::vector<float> one = {1.0f};
  field.Backward(ws, {one, {}, {}}, &grads);
  const FeaturePlanes& planes = field.planes(kGeometryBranch);
  const std::vector<float> g = DensePlaneGrad(grads, kGeometryBranch);
  int nonzero_texels = 0;
  for (int pl = 0; pl < kPlanesPerSet; ++pl) {
    const PlaneShape s = planes.shape(pl);
    for (uint32_t t = planes.plane_offset(pl); t < planes.plane_offset(pl) + s.num_texels(); ++t) {
      bool any = false;
      for (int c = 0; c < kChannels; ++c) any |= g[size_t{t} * kChannels + c] != 0;
      if (!any) continue;
      ++nonzero_texels;
      EXPECT_TRUE(grads.touched(kGeometryBranch, t));
      const int col = (t - planes.plane_offset(pl)) % s.width;
      if (PlaneAxisU(pl % kPlanesPerLevel) == 0) {
        EXPECT_EQ(col, s.width - 1) << "plane " << pl;
      }
    }
  }
  EXPECT_EQ(nonzero_texels, 2 * (2 + 2 + 4));  // per level: xy, xz 2 texels (1-D), yz 4
}

class FastGradientTest : public ::ngf::testing::IsaTest {};

// Finite differences on the float fast path itself (coarse: float rounding of the outputs,
// ≈ 1e-7 relative, divided by the step h = 1e-3 gives ≈ 1e-4 absolute on the derivative).
TEST_P(FastGradientTest, FloatFiniteDifferences) {
  NeuralGraspnessField field = MakeField(SmallConfig(0.2f));
  Rng rng(42);
  Batch batch(rng, 20, field.bounds_W());
  FieldWorkspace ws;
  auto loss = [&]() {
    field.Forward(batch.points, kAllHeads, ws, batch.outputs());
    double l = 0;
    for (size_t i = 0; i < batch.sdf.size(); ++i) {
      l += double(batch.gsdf[i]) * batch.sdf[i] + double(batch.ggrasp[i]) * batch.grasp[i];
    }
    for (size_t i = 0; i < batch.rgb.size(); ++i) l += double(batch.grgb[i]) * batch.rgb[i];
    return l;
  };
  loss();
  FieldGradients grads(field);
  field.Backward(ws, batch.grads(), &grads);
  // Central differences in float with steps h = 1e-3 and h/4. A ReLU kink within the step
  // makes the loss non-smooth there, which shows as disagreement between the two steps: such
  // parameters are skipped and counted (they must stay rare). Float rounding of the loss
  // (≈ 1e-7 relative) over h/4 stays near 1e-4 absolute.
  reference::GradientChecker check(loss, {.step = 1e-3,
                                          .abs_tol = 2e-3,
                                          .rel_tol = 1e-2,
                                          .kink_ratio = 0.25,
                                          .max_kink_fraction = 0.1,
                                          .min_checked = 100});
  for (int b = 0; b < kNumBranches; ++b) {
    const auto touched = grads.touched_texels(b);
    ASSERT_FALSE(touched.empty());
    for (size_t k = 0; k < touched.size(); k += touched.size() / 10 + 1) {
      const size_t i = size_t{touched[k]} * kChannels + k % kChannels;
      check.Check(&field.planes(b).data()[i], grads.plane_grad(b)[i],
                  absl::StrCat(BranchName(b), " plane value ", i));
    }
    for (int i = 0; i < field.decoder(b).num_params(); i += 37) {
      check.Check(&field.decoder(b).params()[i], grads.decoder_grad(b)[i],
                  absl::StrCat(BranchName(b), " decoder param ", i));
    }
  }
  EXPECT_TRUE(check.status().ok()) << check.status();
  std::printf("float FD: %d parameters checked, %d skipped at ReLU kinks\n", check.checked(),
              check.kinks());
}

std::vector<uint32_t> SortedTouched(const FieldGradients& g, int b) {
  std::vector<uint32_t> t(g.touched_texels(b).begin(), g.touched_texels(b).end());
  std::sort(t.begin(), t.end());
  return t;
}

class FieldThreadsTest : public ::ngf::testing::IsaTest {};

// Several slots (run on several threads) give the single-slot result up to float summation
// order; a fixed slot count gives bit-identical results whatever the scheduling.
TEST_P(FieldThreadsTest, PerSlotAccumulationEqualsSingleSlot) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 4);
  const NeuralGraspnessField field = MakeField(SmallConfig(0.3f));
  Rng rng(9);
  Batch batch(rng, 5000, field.bounds_W());
  BatchContext one(field, 1), many(field, 5);
  FieldGradients g1(field), g5(field), g5b(field);
  ASSERT_TRUE(BackwardBatch(field, batch.points, kAllHeads, batch.grads(), &one, &g1).ok());
  ASSERT_TRUE(BackwardBatch(field, batch.points, kAllHeads, batch.grads(), &many, &g5).ok());
  ASSERT_TRUE(BackwardBatch(field, batch.points, kAllHeads, batch.grads(), &many, &g5b).ok());
  for (int b = 0; b < kNumBranches; ++b) {
    EXPECT_EQ(SortedTouched(g1, b), SortedTouched(g5, b));
    EXPECT_TRUE(AllClose(DensePlaneGrad(g5, b), DensePlaneGrad(g1, b), 1e-5, "planes"));
    EXPECT_TRUE(AllClose(g5.decoder_grad(b), g1.decoder_grad(b), 1e-5, "decoders"));
    EXPECT_TRUE(BitEqual(g5.plane_grad(b), g5b.plane_grad(b)));
    EXPECT_TRUE(BitEqual(g5.decoder_grad(b), g5b.decoder_grad(b)));
  }
  // Forward outputs do not depend on the slots at all.
  Batch o1 = batch, o5 = batch;
  ASSERT_TRUE(ForwardBatch(field, batch.points, kAllHeads, o1.outputs(), &one).ok());
  ASSERT_TRUE(ForwardBatch(field, batch.points, kAllHeads, o5.outputs(), &many).ok());
  EXPECT_TRUE(BitEqual(o1.sdf, o5.sdf));
  EXPECT_TRUE(BitEqual(o1.rgb, o5.rgb));
  EXPECT_TRUE(BitEqual(o1.grasp, o5.grasp));
}

// Hand-made per-thread accumulators + Reduce equal one accumulator; Clear really clears.
TEST_P(FieldThreadsTest, ReduceAndClear) {
  const NeuralGraspnessField field = MakeField(SmallConfig(0.3f));
  Rng rng(19);
  Batch batch(rng, 3 * kMaxTile, field.bounds_W());
  FieldWorkspace ws;
  FieldGradients all(field), total(field);
  std::vector<FieldGradients> parts;
  for (int t = 0; t < 3; ++t) parts.emplace_back(field);
  for (int t = 0; t < 3; ++t) {
    const auto pts = absl::MakeConstSpan(batch.points).subspan(t * kMaxTile, kMaxTile);
    const FieldOutputGrads g = {
        absl::MakeConstSpan(batch.gsdf).subspan(t * kMaxTile, kMaxTile),
        absl::MakeConstSpan(batch.grgb).subspan(3 * t * kMaxTile, 3 * kMaxTile),
        absl::MakeConstSpan(batch.ggrasp).subspan(t * kMaxTile, kMaxTile)};
    field.Forward(pts, kAllHeads, ws, {});
    field.Backward(ws, g, &parts[t]);
    field.Backward(ws, g, &all);  // a second Backward on the same Forward is allowed
    parts[t].beta_grad() = 0.5f * (t + 1);
  }
  std::vector<FieldGradients*> ptrs = {&parts[0], &parts[1], &parts[2]};
  Reduce(absl::MakeSpan(ptrs), &total);
  EXPECT_EQ(total.beta_grad(), 3.0f);
  for (int b = 0; b < kNumBranches; ++b) {
    EXPECT_EQ(SortedTouched(total, b), SortedTouched(all, b));
    EXPECT_TRUE(AllClose(DensePlaneGrad(total, b), DensePlaneGrad(all, b), 1e-6, "planes"));
    EXPECT_TRUE(AllClose(total.decoder_grad(b), all.decoder_grad(b), 1e-6, "decoders"));
    for (const FieldGradients& p : parts) {
      EXPECT_TRUE(p.touched_texels(b).empty());
      for (float v : DensePlaneGrad(p, b)) ASSERT_EQ(v, 0.0f);
      for (float v : p.decoder_grad(b)) ASSERT_EQ(v, 0.0f);
    }
  }
  all.Clear();
  for (int b = 0; b < kNumBranches; ++b) {
    for (float v : DensePlaneGrad(all, b)) ASSERT_EQ(v, 0.0f);
    EXPECT_FALSE(all.touched(b, 0));
  }
}

// Equal touched lists (same order) and equal values (==, so ±0 match) at every touched texel.
::testing::AssertionResult SameSparseGrad(const FieldGradients& a, const FieldGradients& b,
                                          int branch) {
  const auto ta = a.touched_texels(branch), tb = b.touched_texels(branch);
  if (!std::equal(ta.begin(), ta.end(), tb.begin(), tb.end())) {
    return ::testing::AssertionFailure()
           << "touched lists differ: " << ta.size() << " vs " << tb.size() << " texels";
  }
  for (uint32_t t : ta) {
    if (!a.touched(branch, t) || !b.touched(branch, t)) {
      return ::testing::AssertionFailure() << "texel " << t << " listed but not touched()";
    }
    for (int c = 0; c < kChannels; ++c) {
      const float x = a.touched_plane_grad(branch)[size_t{t} * kChannels + c];
      const float y = b.touched_plane_grad(branch)[size_t{t} * kChannels + c];
      if (!(x == y)) {
        return ::testing::AssertionFailure()
               << "texel " << t << " channel " << c << ": " << x << " vs " << y;
      }
    }
  }
  return ::testing::AssertionSuccess();
}

class FieldGradientsTest : public ::ngf::testing::IsaTest {};

// Clear only starts a new epoch; stale accumulators must read as zero on the next touch, in
// Backward (the branch-free scatter), Add and TouchTexel, also across the 8-bit epoch wrap.
TEST_P(FieldGradientsTest, ReusedAccumulatorsEqualFreshOnes) {
  const NeuralGraspnessField field = MakeField(SmallConfig(0.3f));
  FieldWorkspace ws;
  FieldGradients reused(field), sum(field);
  Rng rng(23);
  for (int cycle = 0; cycle < 300; ++cycle) {
    Batch batch(rng, 1 + static_cast<int>(rng.UniformInt(kMaxTile)), field.bounds_W());
    const HeadMask heads = cycle % 3 == 0 ? kAllHeads : (1u << (cycle % kNumBranches));
    FieldGradients fresh(field), fresh_sum(field);
    field.Forward(batch.points, heads, ws, {});
    reused.Clear();
    field.Backward(ws, batch.grads(), &reused);
    field.Backward(ws, batch.grads(), &fresh);
    const uint32_t extra = static_cast<uint32_t>(rng.UniformInt(field.planes(0).num_texels()));
    reused.TouchTexel(0, extra)[1] += 1.0f;
    fresh.TouchTexel(0, extra)[1] += 1.0f;
    sum.Clear();
    sum.Add(reused);
    fresh_sum.Add(fresh);
    for (int b = 0; b < kNumBranches; ++b) {
      SCOPED_TRACE(::testing::Message() << "cycle " << cycle << " " << BranchName(b));
      ASSERT_TRUE(SameSparseGrad(reused, fresh, b));
      ASSERT_TRUE(SameSparseGrad(sum, fresh_sum, b));
      ASSERT_TRUE(BitEqual(reused.decoder_grad(b), fresh.decoder_grad(b)));
      std::vector<uint32_t> sorted;
      reused.SortedTouchedTexels(b, &sorted);
      ASSERT_EQ(sorted, SortedTouched(reused, b));
      if (cycle % 97 == 0) {  // the dense view (which also restamps stale texels)
        ASSERT_TRUE(AllClose(DensePlaneGrad(reused, b), DensePlaneGrad(fresh, b), 0, "dense"));
      }
    }
  }
}

class FieldWorkspaceTest : public ::ngf::testing::IsaTest {};

// Forward on a tile, Compact to a subset, Backward == Forward + Backward on the subset alone
// (bit-identical gradients), for every head combination and subsets of every density.
TEST_P(FieldWorkspaceTest, CompactEqualsForwardOnTheKeptSamples) {
  const NeuralGraspnessField field = MakeField(SmallConfig(0.3f));
  Rng rng(41);
  FieldWorkspace ws, ws_ref;
  for (int cycle = 0; cycle < 60; ++cycle) {
    const int n = 1 + static_cast<int>(rng.UniformInt(kMaxTile));
    Batch batch(rng, n, field.bounds_W());
    const HeadMask heads = cycle % 2 == 0 ? kAllHeads : (1u << (cycle % kNumBranches));
    const double keep_p = (cycle % 5) / 4.0;  // 0, ¼, ½, ¾, all
    std::vector<int> keep;
    for (int i = 0; i < n; ++i) {
      if (rng.UniformF() < keep_p) keep.push_back(i);
    }
    Batch kept = batch;
    kept.points.clear();
    kept.gsdf.clear();
    kept.grgb.clear();
    kept.ggrasp.clear();
    for (int i : keep) {
      kept.points.push_back(batch.points[i]);
      kept.gsdf.push_back(batch.gsdf[i]);
      for (int c = 0; c < 3; ++c) kept.grgb.push_back(batch.grgb[3 * i + c]);
      kept.ggrasp.push_back(batch.ggrasp[i]);
    }
    FieldGradients compacted(field), reference(field);
    field.Forward(batch.points, heads, ws, {});
    ws.Compact(keep);
    ASSERT_EQ(ws.size(), static_cast<int>(keep.size()));
    field.Backward(ws, kept.grads(), &compacted);
    field.Forward(kept.points, heads, ws_ref, {});
    field.Backward(ws_ref, kept.grads(), &reference);
    for (int b = 0; b < kNumBranches; ++b) {
      SCOPED_TRACE(::testing::Message() << "cycle " << cycle << " " << BranchName(b));
      ASSERT_TRUE(BitEqual(DensePlaneGrad(compacted, b), DensePlaneGrad(reference, b)));
      ASSERT_TRUE(BitEqual(compacted.decoder_grad(b), reference.decoder_grad(b)));
      std::vector<uint32_t> a, r;
      compacted.SortedTouchedTexels(b, &a);
      reference.SortedTouchedTexels(b, &r);
      ASSERT_EQ(a, r);
    }
  }
}

// Reduce (storage swap into an empty branch, fused add + clear otherwise) against the plain
// texel-by-texel ReduceReference, into an empty and into a non-empty total.
TEST_P(FieldGradientsTest, ReduceEqualsReduceReference) {
  const NeuralGraspnessField field = MakeField(SmallConfig(0.3f));
  FieldWorkspace ws;
  std::vector<FieldGradients> fast, slow;
  for (int t = 0; t < 3; ++t) {
    fast.emplace_back(field);
    slow.emplace_back(field);
  }
  FieldGradients total(field), total_ref(field);
  Rng rng(31);
  for (int round = 0; round < 4; ++round) {
    for (int t = 0; t < 3; ++t) {
      Batch batch(rng, 40 + 30 * t, field.bounds_W());
      // Part 1 has no graspness gradients; round 1 also puts some into the totals first.
      const HeadMask heads = t == 1 ? (kGeometry | kColor) : kAllHeads;
      field.Forward(batch.points, heads, ws, {});
      field.Backward(ws, batch.grads(), &fast[t]);
      field.Backward(ws, batch.grads(), &slow[t]);
      fast[t].beta_grad() = slow[t].beta_grad() = 0.25f * t;
      if (round == 1 && t == 0) {
        field.Backward(ws, batch.grads(), &total);
        field.Backward(ws, batch.grads(), &total_ref);
      }
    }
    std::vector<FieldGradients*> pf, ps;
    for (int t = 0; t < 3; ++t) {
      pf.push_back(&fast[t]);
      ps.push_back(&slow[t]);
    }
    Reduce(absl::MakeSpan(pf), &total);
    ReduceReference(absl::MakeSpan(ps), &total_ref);
    EXPECT_EQ(total.beta_grad(), total_ref.beta_grad());
    for (int b = 0; b < kNumBranches; ++b) {
      SCOPED_TRACE(::testing::Message() << "round " << round << " " << BranchName(b));
      EXPECT_TRUE(SameSparseGrad(total, total_ref, b));
      EXPECT_TRUE(BitEqual(total.decoder_grad(b), total_ref.decoder_grad(b)));
      EXPECT_TRUE(AllClose(DensePlaneGrad(total, b), DensePlaneGrad(total_ref, b), 0, "dense"));
      for (int t = 0; t < 3; ++t) {
        EXPECT_TRUE(fast[t].touched_texels(b).empty());
        for (float v : fast[t].decoder_grad(b)) ASSERT_EQ(v, 0.0f);
      }
    }
    for (int t = 0; t < 3; ++t) EXPECT_EQ(fast[t].beta_grad(), 0.0f);
    if (round != 0) {
      total.Clear();
      total_ref.Clear();
    }
  }
}

class FieldDeterminismTest : public ::ngf::testing::IsaTest {};

// Fixed seed + one slot: a short training run is bit-identical run to run.
TEST_P(FieldDeterminismTest, TrainingRunsAreReproducible) {
  auto run = [](uint64_t seed) {
    NeuralGraspnessField field = MakeField(SmallConfig(0.01f, seed));
    SparseAdam adam = *SparseAdam::Create(field);
    BatchContext ctx(field, 1);
    FieldGradients grads(field);
    Rng rng(DeriveSeed(seed, 1));
    for (int it = 0; it < 4; ++it) {
      Batch batch(rng, 1000, field.bounds_W());
      EXPECT_TRUE(ForwardBatch(field, batch.points, kAllHeads, batch.outputs(), &ctx).ok());
      for (size_t i = 0; i < batch.sdf.size(); ++i) batch.gsdf[i] = batch.sdf[i] - 0.3f;
      EXPECT_TRUE(BackwardBatch(field, batch.points, kAllHeads, batch.grads(), &ctx, &grads).ok());
      grads.beta_grad() = 0.1f;
      adam.Step(grads, &field);
      grads.Clear();
    }
    return field;
  };
  const NeuralGraspnessField a = run(3), b = run(3), c = run(4);
  for (int k = 0; k < kNumBranches; ++k) {
    EXPECT_TRUE(BitEqual(a.planes(k).data(), b.planes(k).data()));
    EXPECT_TRUE(BitEqual(a.decoder(k).params(), b.decoder(k).params()));
    EXPECT_FALSE(BitEqual(a.planes(k).data(), c.planes(k).data()));
  }
  EXPECT_EQ(a.beta(), b.beta());
  EXPECT_NE(a.beta(), 10.0f);
}

NGF_INSTANTIATE_PER_ISA(FastVsReferencePerIsaTest);
NGF_INSTANTIATE_PER_ISA(FieldForwardIsaTest);
NGF_INSTANTIATE_PER_ISA(FieldClampTest);
NGF_INSTANTIATE_PER_ISA(FastGradientTest);
NGF_INSTANTIATE_PER_ISA(FieldThreadsTest);
NGF_INSTANTIATE_PER_ISA(FieldGradientsTest);
NGF_INSTANTIATE_PER_ISA(FieldWorkspaceTest);
NGF_INSTANTIATE_PER_ISA(FieldDeterminismTest);

}  // namespace
}  // namespace ngf::field
