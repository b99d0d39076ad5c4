// The whole mapping loss of a tile — field forward, volume rendering, losses and every backward —
// against the double-precision reference (reference::TileLossReference) on every kernel ISA:
// the loss value, and the gradients the tile step adds against finite differences of the
// reference loss, for plane texels, every third decoder parameter and β. A wrong gradient
// anywhere in the pipeline (a kernel, the renderer's backward, a loss term) fails here.
#include "ngf/mapping/train_tile.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "mapping_test_util.h"
#include "ngf/mapping/mapper.h"
#include "ngf/mapping/train_batch.h"
#include "ngf/reference/gradient_checker.h"
#include "ngf/reference/reference_field.h"
#include "ngf/reference/tile_loss.h"
#include "testing/isa.h"
#include "testing/sphere_scene.h"

namespace ngf::mapping {
namespace {

using field::FieldGradients;
using reference::GradientChecker;
using reference::ReferenceField;

// A field trained briefly on one view of the sphere (so that samples fall in every loss band and
// the weights are peaked), the view's keyframe and a batch of its rays.
struct TileSetup {
  MapperConfig config;
  std::unique_ptr<Mapper> mapper;
  std::vector<Keyframe> keyframes;
  TrainBatch batch;
  int r_lo = 0, r_hi = 0;  // a tile of rays that all have depth, colour and graspness
};

void MakeSetup(bool grasp_phase, TileSetup* s) {
  s->config = testing::SmallConfig();
  s->config.first_view_iterations = 30;
  auto mapper = Mapper::Create(s->config);
  ASSERT_TRUE(mapper.ok()) << mapper.status();
  s->mapper = *std::move(mapper);
  const ::ngf::testing::SphereScene scene;
  const RgbdFrame f = scene.Render(LookAt(Vec3d(0.25, 0.05, 0.3), Vec3d(0, 0, 0.03)), 8);
  const FloatImage target = testing::ObjectTarget(f, 0.8f);
  ASSERT_TRUE(s->mapper->Observe(f, target).ok());
  s->keyframes.push_back(Keyframe::FromFrame(f, target));
  s->config.rays_per_iteration = 60;
  DrawTrainBatch(s->keyframes, {0}, s->mapper->field().bounds_W(), nullptr, s->config, grasp_phase,
                 17, &s->batch);
  const int per_tile = field::kMaxTile / s->batch.samples_per_ray;
  for (int lo = 0; lo + per_tile <= static_cast<int>(s->batch.rays.size()); lo += per_tile) {
    bool all = true;
    for (int r = lo; r < lo + per_tile; ++r) all &= s->batch.rays[r].depth > 0;
    if (all) {
      s->r_lo = lo;
      s->r_hi = lo + per_tile;
      return;
    }
  }
  FAIL() << "no tile of rays with depth";
}

// Exact options: every sample decoded and back-propagated.
TileOptions ExactOptions(const MapperConfig& config, bool grasp_phase) {
  TileOptions o = TileOptions::FromConfig(config, grasp_phase);
  o.head_threshold = 0;
  o.backward_skip = 0;
  o.early_termination = false;
  return o;
}

// Checks the gradients in `grads` of the given branches (planes: ~60 touched texel values each;
// decoders: every third parameter) and, when `beta`, dL/dβ, against central differences of
// the reference loss.
void CheckAgainstReference(ReferenceField& ref, const FieldGradients& grads,
                           std::initializer_list<int> branches, bool beta,
                           const std::function<double()>& loss) {
  double scale = std::abs(grads.beta_grad());
  for (int b : branches) {
    for (uint32_t t : grads.touched_texels(b)) {
      for (int c = 0; c < field::kChannels; ++c) {
        scale = std::max(scale, double(std::abs(grads.touched_plane_grad(b)[t * 32 + c])));
      }
    }
    for (float g : grads.decoder_grad(b)) scale = std::max(scale, double(std::abs(g)));
  }
  ASSERT_GT(scale, 0);
  // Float accumulation over a tile (≤ 128 samples) stays within ~1e-5 of the largest
  // gradient; FD in double with h = 1e-6 is exact to ~1e-9.
  GradientChecker check(
      loss, {.step = 1e-6, .abs_tol = 2e-4 * scale, .rel_tol = 2e-3, .min_checked = 100});
  for (int b : branches) {
    const auto touched = grads.touched_texels(b);
    ASSERT_GT(touched.size(), 10u) << field::BranchName(b);
    const std::vector<float> plane(grads.plane_grad(b).begin(), grads.plane_grad(b).end());
    for (size_t k = 0; k < touched.size(); k += std::max<size_t>(1, touched.size() / 60)) {
      const size_t i = size_t{touched[k]} * field::kChannels + (k * 7) % field::kChannels;
      check.Check(&ref.plane(b)[i], plane[i],
                  absl::StrCat(field::BranchName(b), " plane value ", i));
    }
    for (size_t i = 0; i < ref.decoder(b).size(); i += 3) {
      check.Check(&ref.decoder(b)[i], grads.decoder_grad(b)[i],
                  absl::StrCat(field::BranchName(b), " decoder parameter ", i));
    }
  }
  if (beta) check.Check(&ref.beta(), grads.beta_grad(), "beta");
  EXPECT_TRUE(check.status().ok()) << check.status();
  std::cout << check.checked() << " parameters checked against the reference tile loss\n";
}

class TrainTileTest : public ::ngf::testing::IsaTest {};

TEST_P(TrainTileTest, GeometryTileEqualsTheReferenceLossAndItsGradient) {
  TileSetup s;
  ASSERT_NO_FATAL_FAILURE(MakeSetup(false, &s));
  const field::NeuralGraspnessField& field = s.mapper->field();
  const TileOptions o = ExactOptions(s.config, false);
  FieldGradients grads(field);
  TileSlot slot;
  slot.grads = &grads;
  TrainGeometryTile(field, s.batch, s.r_lo, s.r_hi, o, &slot);
  EXPECT_EQ(slot.samples, (s.r_hi - s.r_lo) * s.batch.samples_per_ray);
  EXPECT_EQ(slot.head_samples, slot.samples);
  EXPECT_EQ(slot.backward_samples, slot.samples);
  EXPECT_TRUE(grads.touched_texels(field::kGraspnessBranch).empty());
  for (float g : grads.decoder_grad(field::kGraspnessBranch)) ASSERT_EQ(g, 0.0f);
  // Every term of phase A is present in this tile.
  EXPECT_GT(slot.terms.free_space, 0);
  EXPECT_GT(slot.terms.center + slot.terms.tail, 0);
  EXPECT_GT(slot.terms.depth, 0);
  EXPECT_GT(slot.terms.color, 0);

  ReferenceField ref(field);
  auto loss = [&] { return reference::TileLossReference(ref, s.batch, s.r_lo, s.r_hi, o, false); };
  const double want = loss();
  EXPECT_NEAR(slot.terms.Total(o.weights), want, 1e-4 * std::abs(want));
  CheckAgainstReference(ref, grads, {field::kGeometryBranch, field::kAppearanceBranch}, true, loss);
}

TEST_P(TrainTileTest, GraspnessTileEqualsTheReferenceLossAndItsGradient) {
  TileSetup s;
  ASSERT_NO_FATAL_FAILURE(MakeSetup(true, &s));
  const field::NeuralGraspnessField& field = s.mapper->field();
  const field::FoldedBranch folded = field::FoldedBranch::Fold(field, field::kGeometryBranch);
  const TileOptions o = ExactOptions(s.config, true);
  FieldGradients grads(field);
  TileSlot slot;
  slot.grads = &grads;
  TrainGraspnessTile(field, folded, s.batch, s.r_lo, s.r_hi, o, &slot);
  for (int b : {field::kGeometryBranch, field::kAppearanceBranch}) {
    EXPECT_TRUE(grads.touched_texels(b).empty());
    for (float g : grads.decoder_grad(b)) ASSERT_EQ(g, 0.0f);
  }
  EXPECT_EQ(grads.beta_grad(), 0.0f);
  EXPECT_GT(slot.terms.graspness, 0);

  ReferenceField ref(field);
  auto loss = [&] { return reference::TileLossReference(ref, s.batch, s.r_lo, s.r_hi, o, true); };
  const double want = loss();
  EXPECT_NEAR(slot.terms.Total(o.weights), want, 1e-4 * std::abs(want));
  CheckAgainstReference(ref, grads, {field::kGraspnessBranch}, false, loss);
}

// The shortcuts of the defaults stay close to the exact tile step (their effect on training
// is bounded in mapper_test.cc; here on one tile's gradient).
TEST_P(TrainTileTest, DefaultShortcutsStayCloseToTheExactGradient) {
  TileSetup s;
  ASSERT_NO_FATAL_FAILURE(MakeSetup(false, &s));
  const field::NeuralGraspnessField& field = s.mapper->field();
  FieldGradients exact(field), fast(field);
  TileSlot a, b;
  a.grads = &exact;
  b.grads = &fast;
  TrainGeometryTile(field, s.batch, s.r_lo, s.r_hi, ExactOptions(s.config, false), &a);
  TrainGeometryTile(field, s.batch, s.r_lo, s.r_hi, TileOptions::FromConfig(s.config, false), &b);
  EXPECT_LT(b.backward_samples, a.backward_samples);
  EXPECT_LE(b.head_samples, a.head_samples);
  for (int br : {field::kGeometryBranch, field::kAppearanceBranch}) {
    const auto ge = exact.plane_grad(br), gf = fast.plane_grad(br);
    double num = 0, den = 0;
    for (size_t i = 0; i < ge.size(); ++i) {
      num += (double(ge[i]) - gf[i]) * (double(ge[i]) - gf[i]);
      den += double(ge[i]) * ge[i];
    }
    const double rel = std::sqrt(num / den);
    std::cout << field::BranchName(br) << " plane gradient, shortcuts vs exact: relative L2 " << rel
              << "\n";
    EXPECT_LT(rel, 0.25) << field::BranchName(br);
  }
  const double la = a.terms.Total(s.config.weights), lb = b.terms.Total(s.config.weights);
  std::cout << "tile loss exact " << la << ", with shortcuts " << lb << "\n";
  EXPECT_NEAR(lb, la, 1e-2 * la);
}

NGF_INSTANTIATE_PER_ISA(TrainTileTest);

}  // namespace
}  // namespace ngf::mapping
