#include "ngf/mapping/mapper.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "mapping_test_util.h"
#include "testing/isa.h"
#include "testing/sphere_scene.h"

namespace ngf::mapping {
namespace {

using ::ngf::testing::SphereScene;

using testing::ObjectTarget;
using testing::SmallConfig;

TEST(MapperTest, RejectsBadFramesAndKeepsState) {
  auto mapper = Mapper::Create(SmallConfig());
  ASSERT_TRUE(mapper.ok()) << mapper.status();
  SphereScene scene;
  const RgbdFrame good = scene.Render(LookAt(Vec3d(0.3, 0.0, 0.3), Vec3d(0, 0, 0.03)), 8);

  RgbdFrame wrong_size = good;
  wrong_size.depth_m = DepthImage(10, 10, 1, 0.3f);
  auto a = (*mapper)->Observe(wrong_size, {});
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("depth"), std::string::npos) << a.status();

  RgbdFrame nan_pose = good;
  nan_pose.T_W_C.t().x() = std::nan("");
  auto b = (*mapper)->Observe(nan_pose, {});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("T_W_C"), std::string::npos) << b.status();

  RgbdFrame non_rigid = good;
  non_rigid.T_W_C.R() *= 1.1;
  EXPECT_FALSE((*mapper)->Observe(non_rigid, {}).ok());

  RgbdFrame zero = good;
  zero.depth_m = DepthImage(good.depth_m.width(), good.depth_m.height(), 1, 0.0f);
  auto c = (*mapper)->Observe(zero, {});
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("no valid pixel"), std::string::npos) << c.status();

  RgbdFrame far = good;
  far.T_W_C = LookAt(Vec3d(3.0, 3.0, 3.0), Vec3d(4, 4, 4));
  auto d = (*mapper)->Observe(far, {});
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("bounds"), std::string::npos) << d.status();

  auto e = (*mapper)->Observe(good, FloatImage(3, 3, 1, 0.0f));
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("graspness"), std::string::npos);
  FloatImage nan_target(good.depth_m.width(), good.depth_m.height(), 1, 0.5f);
  nan_target.at(7, 5) = std::nanf("");
  auto g = (*mapper)->Observe(good, nan_target);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("pixel (7, 5)"), std::string::npos) << g.status();
  nan_target.at(7, 5) = 1.5f;
  auto big = (*mapper)->Observe(good, nan_target);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.status().message().find("[0, 1]"), std::string::npos) << big.status();

  EXPECT_TRUE((*mapper)->keyframes().empty());
  EXPECT_EQ((*mapper)->adam().step(field::kGeometryPlanesGroup), 0);
  auto ok = (*mapper)->Observe(good, {});
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_EQ((*mapper)->keyframes().size(), 1u);
}

class MapperIsaTest : public ::ngf::testing::IsaTest {};

TEST_P(MapperIsaTest, LossDecreasesAndGraspnessIsLearned) {
  auto mapper = Mapper::Create(SmallConfig());
  ASSERT_TRUE(mapper.ok());
  SphereScene scene;
  const RgbdFrame f = scene.Render(LookAt(Vec3d(0.25, 0.05, 0.3), Vec3d(0, 0, 0.03)), 8);
  const FloatImage target = ObjectTarget(f, 0.8f);
  auto st = (*mapper)->Observe(f, target);
  ASSERT_TRUE(st.ok()) << st.status();
  EXPECT_EQ(st->phase_a.iterations, 20);
  EXPECT_EQ(st->phase_b.iterations, 20);
  EXPECT_LT(st->phase_a.last_loss, st->phase_a.first_loss);
  EXPECT_LT(st->phase_b.last_loss, st->phase_b.first_loss);
}

TEST_P(MapperIsaTest, SameSeedSameResult) {
  SphereScene scene;
  const RgbdFrame f = scene.Render(LookAt(Vec3d(0.25, 0.05, 0.3), Vec3d(0, 0, 0.03)), 8);
  for (int slots : {1, 2}) {
    double losses[2];
    float beta[2];
    for (int k = 0; k < 2; ++k) {
      MapperConfig c = SmallConfig();
      c.num_slots = slots;
      auto mapper = Mapper::Create(c);
      ASSERT_TRUE(mapper.ok());
      auto st = (*mapper)->Observe(f, {});
      ASSERT_TRUE(st.ok());
      losses[k] = st->phase_a.last_loss;
      beta[k] = (*mapper)->field().beta();
    }
    EXPECT_EQ(losses[0], losses[1]) << slots << " slots";
    EXPECT_EQ(beta[0], beta[1]) << slots << " slots";
  }
}

// Several views of a single sphere: the rendered depth converges to the
// measured one, < 2 mm on interior pixels of the 160×90 views (≈ 1.4 mm with
// the defaults; ESLAM's α and centre weight give ≈ 3.5 mm), and so does the
// TSDF zero crossing.
TEST_P(MapperIsaTest, SingleSphereOverfitsDepth) {
  MapperConfig cfg = SmallConfig();
  cfg.first_view_iterations = 300;
  cfg.iterations_per_phase = 150;
  cfg.train_graspness = false;
  auto mapper = Mapper::Create(cfg);
  ASSERT_TRUE(mapper.ok());
  SphereScene scene;
  std::vector<RgbdFrame> frames;
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2 + 0.3;
    frames.push_back(scene.Render(
        LookAt(Vec3d(0.28 * std::cos(a), 0.28 * std::sin(a), 0.28), Vec3d(0, 0, 0.03)), 8));
    auto st = (*mapper)->Observe(frames.back(), {});
    ASSERT_TRUE(st.ok()) << st.status();
  }
  // Object pixels away from the silhouette (all 8 neighbours on the sphere):
  // at a depth discontinuity the rendered depth legitimately mixes surfaces.
  double err = 0, surf_err = 0, signed_err = 0, surf_signed = 0;
  size_t n = 0;
  for (const RgbdFrame& f : frames) {
    auto view = (*mapper)->Render(f.intrinsics, f.T_W_C, &f.depth_m);
    ASSERT_TRUE(view.ok());
    const int W = f.depth_m.width(), H = f.depth_m.height();
    for (int v = 1; v + 1 < H; ++v) {
      for (int u = 1; u + 1 < W; ++u) {
        bool interior = true;
        for (int dv = -1; dv <= 1; ++dv) {
          for (int du = -1; du <= 1; ++du) interior &= f.label.at(u + du, v + dv) == 1;
        }
        if (!interior) continue;
        err += std::abs(view->depth_m.at(u, v) - f.depth_m.at(u, v));
        signed_err += view->depth_m.at(u, v) - f.depth_m.at(u, v);
        surf_err += std::abs(view->surface_depth_m.at(u, v) - f.depth_m.at(u, v));
        surf_signed += view->surface_depth_m.at(u, v) - f.depth_m.at(u, v);
        ++n;
      }
    }
  }
  ASSERT_GT(n, 100u);
  const double mean_err = err / n, mean_surf = surf_err / n;
  std::cout << "beta " << (*mapper)->field().beta() << " sphere depth L1 " << mean_err * 1000
            << " mm (bias " << signed_err / n * 1000 << " mm), surface depth L1 "
            << mean_surf * 1000 << " mm (bias " << surf_signed / n * 1000 << " mm) over " << n
            << " interior pixels\n";
  EXPECT_LT(mean_surf, 0.002);
  EXPECT_LT(mean_err, 0.002);
}

}  // namespace
}  // namespace ngf::mapping

namespace ngf::mapping {
namespace {

// Skipping colour / graspness at samples of negligible weight changes the
// training only slightly; 0 evaluates every sample.
TEST_P(MapperIsaTest, HeadWeightThresholdIsANearlyExactShortcut) {
  SphereScene scene;
  const RgbdFrame f = scene.Render(LookAt(Vec3d(0.25, 0.05, 0.3), Vec3d(0, 0, 0.03)), 8);
  const FloatImage target = ObjectTarget(f, 0.8f);
  double a[2], b[2];
  for (int k = 0; k < 2; ++k) {
    MapperConfig c = SmallConfig();
    c.head_weight_threshold = k == 0 ? 0.0f : 1e-3f;
    auto mapper = Mapper::Create(c);
    ASSERT_TRUE(mapper.ok());
    auto st = (*mapper)->Observe(f, target);
    ASSERT_TRUE(st.ok());
    a[k] = st->phase_a.last_terms.color;
    b[k] = st->phase_b.last_terms.graspness;
  }
  std::cout << "colour loss exact " << a[0] << " shortcut " << a[1] << "; graspness loss exact "
            << b[0] << " shortcut " << b[1] << "\n";
  EXPECT_NEAR(a[1], a[0], 0.1 * a[0]);
  EXPECT_NEAR(b[1], b[0], 0.1 * b[0]);
  MapperConfig bad = SmallConfig();
  bad.head_weight_threshold = -1;
  auto m = Mapper::Create(bad);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("head_weight_threshold"), std::string::npos);
}

// Phase B's early termination skips geometry past the point where a ray is
// opaque, and changes nothing the graspness head sees.
TEST_P(MapperIsaTest, PhaseBEarlyTerminationChangesNothing) {
  SphereScene scene;
  const RgbdFrame f0 = scene.Render(LookAt(Vec3d(0.25, 0.05, 0.3), Vec3d(0, 0, 0.03)), 8);
  const RgbdFrame f1 = scene.Render(LookAt(Vec3d(0.05, 0.25, 0.3), Vec3d(0, 0, 0.03)), 8);
  const FloatImage target = ObjectTarget(f0, 0.7f);
  double loss[2];
  int64_t samples[2];
  float g[2];
  for (int k = 0; k < 2; ++k) {
    MapperConfig c = SmallConfig();
    c.first_view_iterations = 40;
    c.iterations_per_phase = 20;
    c.phase_b_early_termination = k == 1;
    auto mapper = Mapper::Create(c);
    ASSERT_TRUE(mapper.ok());
    ASSERT_TRUE((*mapper)->Observe(f0, target).ok());
    auto st = (*mapper)->Observe(f1, target);
    ASSERT_TRUE(st.ok());
    loss[k] = st->phase_b.last_terms.graspness;
    samples[k] = st->phase_b.samples;
    auto view = (*mapper)->Render(f0.intrinsics, f0.T_W_C, &f0.depth_m);
    ASSERT_TRUE(view.ok());
    g[k] = view->graspness.at(f0.depth_m.width() / 2, f0.depth_m.height() / 2);
  }
  std::cout << "phase B graspness loss " << loss[0] << " / " << loss[1] << ", geometry samples "
            << samples[0] << " / " << samples[1] << "\n";
  EXPECT_LT(samples[1], samples[0]);
  EXPECT_NEAR(loss[1], loss[0], 1e-4 * loss[0]);
  EXPECT_NEAR(g[1], g[0], 1e-4f);
}

// After Observe the mapper holds the geometry folded as phase A left it (the
// TSDF phase B, the mesh refresh and Render read); mutable access drops it.
TEST_P(MapperIsaTest, FoldedGeometryFollowsTheField) {
  auto mapper = Mapper::Create(SmallConfig());
  ASSERT_TRUE(mapper.ok());
  EXPECT_EQ((*mapper)->folded_geometry(), nullptr);
  SphereScene scene;
  const RgbdFrame f0 = scene.Render(LookAt(Vec3d(0.25, 0.05, 0.3), Vec3d(0, 0, 0.03)), 8);
  FloatImage target(f0.depth_m.width(), f0.depth_m.height(), 1, 0.5f);
  ASSERT_TRUE((*mapper)->Observe(f0, target).ok());
  const field::FoldedBranch* folded = (*mapper)->folded_geometry();
  ASSERT_NE(folded, nullptr);
  const field::NeuralGraspnessField& f = (*mapper)->field();
  Rng rng(4);
  std::vector<Vec3f> pts(100);
  for (Vec3f& p : pts) {
    for (int a = 0; a < 3; ++a) {
      p[a] = static_cast<float>(rng.Uniform(f.bounds_W().min[a], f.bounds_W().max[a]));
    }
  }
  std::vector<float> fast(pts.size()), ref(pts.size());
  folded->Evaluate(pts, absl::MakeSpan(fast));
  field::FieldWorkspace ws;
  f.Forward(pts, field::kGeometry, ws, {absl::MakeSpan(ref), {}, {}});
  for (size_t i = 0; i < pts.size(); ++i) EXPECT_NEAR(fast[i], ref[i], 1e-5f) << i;
  // The graspness branch is folded at the end of Observe as well.
  const field::FoldedBranch* grasp = (*mapper)->folded_graspness();
  ASSERT_NE(grasp, nullptr);
  grasp->Evaluate(pts, absl::MakeSpan(fast));
  f.Forward(pts, field::kGraspness, ws, {{}, {}, absl::MakeSpan(ref)});
  for (size_t i = 0; i < pts.size(); ++i) EXPECT_NEAR(fast[i], ref[i], 1e-5f) << i;
  (void)(*mapper)->mutable_field();
  EXPECT_EQ((*mapper)->folded_geometry(), nullptr);
  EXPECT_EQ((*mapper)->folded_graspness(), nullptr);
}

// Render evaluates colour and graspness only where the weight reaches the
// head threshold: depth and weights are unchanged, colour and graspness stay
// within the bound (40 samples × threshold × max |value|) of the exact render,
// and far fewer samples reach the heads (it is faster: render_ms in
// `ngf bench observe`).
TEST_P(MapperIsaTest, RenderHeadThresholdIsABoundedShortcut) {
  auto mapper = Mapper::Create(SmallConfig());
  ASSERT_TRUE(mapper.ok());
  SphereScene scene;
  const RgbdFrame f0 = scene.Render(LookAt(Vec3d(0.25, 0.05, 0.3), Vec3d(0, 0, 0.03)), 8);
  const FloatImage target = ObjectTarget(f0, 0.7f);
  ASSERT_TRUE((*mapper)->Observe(f0, target).ok());
  auto fast = (*mapper)->Render(f0.intrinsics, f0.T_W_C, nullptr);
  auto exact = (*mapper)->Render(f0.intrinsics, f0.T_W_C, nullptr, 0.0f);
  ASSERT_TRUE(fast.ok() && exact.ok());
  const float bound = 40 * 1e-3f * 1.5f;  // |rgb| ≤ 1, |graspness| ≲ 1.5
  float worst_rgb = 0, worst_g = 0;
  int differ = 0;
  for (int v = 0; v < f0.depth_m.height(); ++v) {
    for (int u = 0; u < f0.depth_m.width(); ++u) {
      ASSERT_EQ(fast->depth_m.at(u, v), exact->depth_m.at(u, v));
      ASSERT_EQ(fast->weight_sum.at(u, v), exact->weight_sum.at(u, v));
      for (int c = 0; c < 3; ++c) {
        worst_rgb = std::max(worst_rgb, std::abs(fast->rgb.at(u, v, c) - exact->rgb.at(u, v, c)));
      }
      const float dg = std::abs(fast->graspness.at(u, v) - exact->graspness.at(u, v));
      worst_g = std::max(worst_g, dg);
      differ += dg > 0;
    }
  }
  std::cout << "render threshold: worst |drgb| " << worst_rgb << ", |dg| " << worst_g << " ("
            << differ << " pixels differ)\n";
  EXPECT_LT(worst_rgb, bound);
  EXPECT_LT(worst_g, bound);
  EXPECT_GT(differ, 0);  // the shortcut is taken
  EXPECT_FALSE((*mapper)->Render(f0.intrinsics, f0.T_W_C, nullptr, 1.0f).ok());
}

// Skipping the geometry backward of samples with a negligible gradient skips
// most samples after the first view and changes the training only slightly;
// 0 back-propagates every sample.
TEST_P(MapperIsaTest, GeometryBackwardSkipIsANearlyExactShortcut) {
  SphereScene scene;
  const RgbdFrame f0 = scene.Render(LookAt(Vec3d(0.25, 0.05, 0.3), Vec3d(0, 0, 0.03)), 8);
  const RgbdFrame f1 = scene.Render(LookAt(Vec3d(0.05, 0.25, 0.3), Vec3d(0, 0, 0.03)), 8);
  double sdf[2], depth[2];
  int64_t backward[2], samples[2];
  for (int k = 0; k < 2; ++k) {
    MapperConfig c = SmallConfig();
    c.first_view_iterations = 60;
    c.iterations_per_phase = 30;
    c.train_graspness = false;
    c.geometry_backward_skip = k == 0 ? 0.0f : 0.05f;
    auto mapper = Mapper::Create(c);
    ASSERT_TRUE(mapper.ok());
    ASSERT_TRUE((*mapper)->Observe(f0, {}).ok());
    auto st = (*mapper)->Observe(f1, {});
    ASSERT_TRUE(st.ok());
    const render::LossTerms& t = st->phase_a.last_terms;
    const render::LossWeights& w = c.weights;
    sdf[k] = w.free_space * t.free_space + w.sdf_center * t.center + w.sdf_tail * t.tail;
    depth[k] = t.depth;
    backward[k] = st->phase_a.backward_samples;
    samples[k] = st->phase_a.samples;
  }
  std::cout << "second view, last iteration: SDF loss terms exact " << sdf[0] << " skip " << sdf[1]
            << "; depth " << depth[0] << " / " << depth[1] << "; backward fraction "
            << static_cast<double>(backward[1]) / samples[1] << "\n";
  EXPECT_EQ(backward[0], samples[0]);
  EXPECT_LT(backward[1], samples[1] / 2);
  EXPECT_NEAR(sdf[1], sdf[0], 0.2 * sdf[0]);
  EXPECT_NEAR(depth[1], depth[0], 0.2 * depth[0]);
  MapperConfig bad = SmallConfig();
  bad.geometry_backward_skip = 1.5f;
  auto m = Mapper::Create(bad);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("geometry_backward_skip"), std::string::npos);
  EXPECT_NE(m.status().message().find("1.5"), std::string::npos);
}

NGF_INSTANTIATE_PER_ISA(MapperIsaTest);

}  // namespace
}  // namespace ngf::mapping
