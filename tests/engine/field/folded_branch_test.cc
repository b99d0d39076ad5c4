#include "ngf/field/folded_branch.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "field_test_util.h"
#include "ngf/field/field.h"
#include "testing/isa.h"

namespace ngf::field {
namespace {

using testing::AllClose;
using testing::MakeField;
using testing::RandomPoints;
using testing::SmallConfig;

// Forward of one head over any number of points, tile by tile.
std::vector<float> ForwardHead(const NeuralGraspnessField& field, int branch,
                               const std::vector<Vec3f>& pts) {
  const int k = HeadDim(branch);
  std::vector<float> out(k * pts.size());
  FieldWorkspace ws;
  for (size_t lo = 0; lo < pts.size(); lo += kMaxTile) {
    const size_t n = std::min<size_t>(kMaxTile, pts.size() - lo);
    FieldOutputs o;
    absl::Span<float> dst = absl::MakeSpan(out).subspan(k * lo, k * n);
    (branch == kGeometryBranch ? o.sdf : branch == kAppearanceBranch ? o.rgb : o.grasp) = dst;
    field.Forward(absl::MakeConstSpan(pts).subspan(lo, n), 1u << branch, ws, o);
  }
  return out;
}

std::vector<float> Evaluate(const FoldedBranch& f, const std::vector<Vec3f>& pts) {
  std::vector<float> out(f.out_dim() * pts.size());
  f.Evaluate(pts, absl::MakeSpan(out));
  return out;
}

// Points inside and outside the box, on its faces and corners, and a NaN.
std::vector<Vec3f> TestPoints(const Bounds3f& box, int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Vec3f> pts = RandomPoints(rng, n, box);
  pts.push_back(box.min);
  pts.push_back(box.max);
  pts.push_back(Vec3f(box.max.x(), box.min.y(), 0.5f * (box.min.z() + box.max.z())));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  pts.push_back(Vec3f(nan, 0.0f, 0.05f));
  return pts;
}

class FoldedBranchTest : public ::ngf::testing::IsaTest {};

TEST_P(FoldedBranchTest, EqualsForwardOnEveryHead) {
  // Large plane values so that the heads are far from their bias-only output.
  const NeuralGraspnessField field = MakeField(SmallConfig(/*init_std=*/0.5f));
  const std::vector<Vec3f> pts = TestPoints(field.bounds_W(), 1000, 3);
  for (int b = 0; b < kNumBranches; ++b) {
    SCOPED_TRACE(BranchName(b));
    const FoldedBranch folded = FoldedBranch::Fold(field, b);
    EXPECT_EQ(folded.branch(), b);
    EXPECT_EQ(folded.out_dim(), HeadDim(b));
    EXPECT_EQ(folded.bytes(), size_t{field.planes(b).num_texels()} * 16 * sizeof(float));
    const std::vector<float> fast = Evaluate(folded, pts);
    const std::vector<float> ref = ForwardHead(field, b, pts);
    EXPECT_TRUE(AllClose(fast, ref, 1e-5, "folded vs Forward"));
    // The outputs vary: a fold that ignored the planes would give one value.
    const auto [lo, hi] = std::minmax_element(ref.begin(), ref.end());
    EXPECT_GT(*hi - *lo, 0.05f);
  }
}

TEST_P(FoldedBranchTest, EqualsForwardOnGraspNetShapesForAnyCount) {
  FieldConfig c;
  c.init_std = 0.3f;
  const NeuralGraspnessField field = MakeField(c);
  const FoldedBranch folded = FoldedBranch::Fold(field, kGeometryBranch);
  for (int n : {1, 127, 128, 129, 777}) {
    SCOPED_TRACE(n);
    const std::vector<Vec3f> pts = TestPoints(field.bounds_W(), n, 10 + n);
    EXPECT_TRUE(AllClose(Evaluate(folded, pts), ForwardHead(field, kGeometryBranch, pts), 1e-5,
                         "folded vs Forward"));
  }
}

TEST_P(FoldedBranchTest, IsASnapshotOfTheFieldWhenFolded) {
  NeuralGraspnessField field = MakeField(SmallConfig(0.5f));
  const std::vector<Vec3f> pts = TestPoints(field.bounds_W(), 200, 5);
  const FoldedBranch before = FoldedBranch::Fold(field, kGeometryBranch);
  const std::vector<float> old_out = ForwardHead(field, kGeometryBranch, pts);
  for (float& v : field.planes(kGeometryBranch).data()) v = -v;
  field.decoder(kGeometryBranch).params()[Mlp::kB1Offset] += 1.0f;
  const std::vector<float> new_out = ForwardHead(field, kGeometryBranch, pts);
  EXPECT_TRUE(AllClose(Evaluate(before, pts), old_out, 1e-5, "old snapshot"));
  EXPECT_FALSE(AllClose(old_out, new_out, 1e-3, "the change is visible"));
  EXPECT_TRUE(AllClose(Evaluate(FoldedBranch::Fold(field, kGeometryBranch), pts), new_out, 1e-5,
                       "new snapshot"));
}

NGF_INSTANTIATE_PER_ISA(FoldedBranchTest);

}  // namespace
}  // namespace ngf::field
