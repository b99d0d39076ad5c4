// Scene::PlanNext on a toy scene: a sphere on a table mapped from one side.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ngf/core/status.h"
#include "ngf/planning/ranking.h"
#include "ngf/scene/scene.h"
#include "testing/sphere_scene.h"

namespace ngf::scene {
namespace {

using ::ngf::testing::SphereScene;

// A real GraspnessModel that needs only depth: 0.8 where the back-projected point is more than
// 1.5 cm above the table (the sphere), 0 elsewhere, so it works on rendered pseudo-depth too.
class HeightModel : public graspness::GraspnessModel {
 public:
  absl::StatusOr<FloatImage> Predict(const RgbdFrame& f) const override {
    NGF_RETURN_IF_ERROR(f.Validate());
    FloatImage g(f.depth_m.width(), f.depth_m.height(), 1, 0.0f);
    for (int v = 0; v < g.height(); ++v) {
      for (int u = 0; u < g.width(); ++u) {
        const float z = f.depth_m.at(u, v);
        if (!(z > 0)) continue;
        const Vec3d p_C((u - f.intrinsics.cx) / f.intrinsics.fx * z,
                        (v - f.intrinsics.cy) / f.intrinsics.fy * z, z);
        g.at(u, v) = (f.T_W_C * p_C).z() > 0.015 ? 0.8f : 0.0f;
      }
    }
    return g;
  }
  std::string name() const override { return "height-model"; }
};

// Records the size of the frames it sees; predicts 1 on the left half of them, 0 elsewhere.
class SpyModel : public graspness::GraspnessModel {
 public:
  absl::StatusOr<FloatImage> Predict(const RgbdFrame& f) const override {
    width = f.depth_m.width();
    height = f.depth_m.height();
    FloatImage g(f.depth_m.width(), f.depth_m.height(), 1, 0.0f);
    for (int v = 0; v < g.height(); ++v) {
      for (int u = 0; u < g.width() / 2; ++u) g.at(u, v) = 1.0f;
    }
    return g;
  }
  std::string name() const override { return "spy"; }
  mutable std::atomic<int> width{0}, height{0};
};

std::vector<double> Gains(const PlanResult& plan) {
  std::vector<double> g;
  for (const ScoredCandidate& c : plan.candidates) g.push_back(c.gain);
  return g;
}

SceneConfig ToyConfig() {
  SceneConfig c;
  c.mapper.field.bounds_W = Bounds3f(Vec3f(-0.15f, -0.15f, -0.01f), Vec3f(0.15f, 0.15f, 0.15f));
  c.mapper.first_view_iterations = 150;
  c.mapper.iterations_per_phase = 60;
  c.mapper.rays_per_iteration = 1000;
  c.mapper.seed = 5;
  return c;
}

SE3 ViewAt(double azimuth_rad) {
  return LookAt(Vec3d(0.25 * std::cos(azimuth_rad), 0.25 * std::sin(azimuth_rad), 0.22),
                Vec3d(0, 0, 0.03));
}

class PlanNextTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto scene = Scene::Create(ToyConfig(), std::make_shared<HeightModel>());
    ASSERT_TRUE(scene.ok()) << scene.status();
    SphereScene sphere;
    for (double a : {0.0, 0.25, -0.25, 0.0}) {
      ASSERT_TRUE((*scene)->Observe(sphere.Render(ViewAt(a), 8)).ok());
    }
    scene_ = scene->release();
  }
  static void TearDownTestSuite() { delete scene_; }
  static CameraIntrinsics K() { return CameraIntrinsics::RealSenseD435(); }
  static Scene* scene_;
};
Scene* PlanNextTest::scene_ = nullptr;

// The views near the mapped arc agree with the network (what disagrees is the silhouette
// band); the far side disagrees most and is chosen; observing it removes most of its gain.
TEST(PlanNextGainTest, TheUnseenSideWinsAndObservingItRemovesItsGain) {
  auto scene = Scene::Create(ToyConfig(), std::make_shared<HeightModel>());
  ASSERT_TRUE(scene.ok()) << scene.status();
  SphereScene sphere;
  for (double a : {0.0, 0.25, -0.25, 0.0}) {
    ASSERT_TRUE((*scene)->Observe(sphere.Render(ViewAt(a), 8)).ok());
  }
  const CameraIntrinsics K = CameraIntrinsics::RealSenseD435();
  const std::vector<planning::CandidateView> candidates = {
      {ViewAt(0.0), 0}, {ViewAt(0.25), 1}, {ViewAt(2.4), 2}};
  for (planning::GainForm form : {planning::GainForm::kBinarizedMean, planning::GainForm::kEq6}) {
    SCOPED_TRACE(planning::GainFormName(form));
    PlanOptions options;
    options.gain_form = form;
    auto plan = (*scene)->PlanNext(K, candidates, options);
    ASSERT_TRUE(plan.ok()) << plan.status();
    ASSERT_EQ(plan->candidates.size(), 3u);
    const double seen = std::max(plan->candidates[0].gain, plan->candidates[1].gain);
    EXPECT_LT(seen, 0.1);
    // Eq. 6 sums signed differences, which partly cancel: a smaller contrast.
    EXPECT_GT(plan->candidates[2].gain, (form == planning::GainForm::kEq6 ? 1.5 : 2.0) * seen);
    EXPECT_EQ(plan->choice, 2);
    EXPECT_GT(plan->render_ms, 0);
    EXPECT_GT(plan->model_ms, 0);
  }
  const double before = (*(*scene)->PlanNext(K, candidates)).candidates[2].gain;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE((*scene)->Observe(sphere.Render(ViewAt(2.4), 8)).ok());
  }
  const double after = (*(*scene)->PlanNext(K, candidates)).candidates[2].gain;
  EXPECT_LT(after, 0.5 * before) << before << " -> " << after;
}

// The fast near-surface render ranks candidates as the full (training-sampling) render does.
TEST_F(PlanNextTest, NearSurfaceRenderRanksLikeTheFullRender) {
  std::vector<planning::CandidateView> candidates;
  for (int k = 0; k < 12; ++k) candidates.push_back({ViewAt(k * 0.5), k});
  PlanOptions fast, full;
  full.render = PlanRender::kFull;
  auto a = scene_->PlanNext(K(), candidates, fast);
  auto b = scene_->PlanNext(K(), candidates, full);
  ASSERT_TRUE(a.ok() && b.ok());
  const std::vector<double> ga = Gains(*a), gb = Gains(*b);
  auto rho = planning::SpearmanRho(ga, gb);
  ASSERT_TRUE(rho.ok());
  // Six of the twelve gains lie within 0.10–0.13, where the two estimators may swap neighbours:
  // ρ is 0.87 with the default 16 + 12 samples (0.9 with 8 + 8, which ranks less like the dense
  // reference, the issue's, below and in `ngf bench plan`); a broken render gives ρ near 0.
  EXPECT_GE(*rho, 0.85);
  // The fast choice is among the full render's best two.
  int better = 0;
  for (double g : gb) better += g > gb[a->choice];
  EXPECT_LE(better, 1);
  EXPECT_LT(a->render_ms, b->render_ms);
}

TEST_F(PlanNextTest, ZeroOneAndManyCandidatesAndRandomIsSeeded) {
  auto none = scene_->PlanNext(K(), {});
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->choice, -1);
  EXPECT_EQ(none->chosen(), nullptr);
  auto one = scene_->PlanNext(K(), std::vector<planning::CandidateView>{{ViewAt(2.0), 7}});
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one->choice, 0);
  EXPECT_EQ(one->chosen()->view.view_index, 7);
  std::vector<planning::CandidateView> many;
  for (int k = 0; k < 6; ++k) many.push_back({ViewAt(k), k});
  PlanOptions random;
  random.policy = PlanPolicy::kRandom;
  random.seed = 3;
  auto a = scene_->PlanNext(K(), many, random);
  auto b = scene_->PlanNext(K(), many, random);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->choice, b->choice);
  for (size_t i = 0; i < many.size(); ++i) EXPECT_EQ(a->candidates[i].gain, b->candidates[i].gain);
  random.seed = 4;
  auto c = scene_->PlanNext(K(), many, random);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(a->candidates[0].gain, c->candidates[0].gain);
  // Identical calls of ours give identical gains.
  auto d = scene_->PlanNext(K(), many), e = scene_->PlanNext(K(), many);
  ASSERT_TRUE(d.ok() && e.ok());
  for (size_t i = 0; i < many.size(); ++i) EXPECT_EQ(d->candidates[i].gain, e->candidates[i].gain);
  EXPECT_EQ(d->choice, e->choice);
}

// PlanOptions::interrupt ends the plan early: the scored prefix equals the full plan's, the rest
// has no gain, the choice is the best of the prefix, and the stop rule is skipped.
TEST_F(PlanNextTest, InterruptKeepsTheScoredPrefix) {
  std::vector<planning::CandidateView> many;
  for (int k = 0; k < 6; ++k) many.push_back({ViewAt(k), k});
  PlanOptions o;
  o.stop.min_grasps = 1;
  auto full = scene_->PlanNext(K(), many, o);
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_FALSE(full->interrupted);
  EXPECT_EQ(full->scored, 6);
  EXPECT_GE(full->good_grasps, 0);
  std::vector<int> asked;
  o.interrupt = [&](int scored) {
    asked.push_back(scored);
    return scored >= 2;
  };
  auto part = scene_->PlanNext(K(), many, o);
  ASSERT_TRUE(part.ok()) << part.status();
  EXPECT_TRUE(part->interrupted);
  EXPECT_EQ(part->scored, 2);
  EXPECT_EQ(asked, (std::vector<int>{0, 1, 2}));
  ASSERT_EQ(part->candidates.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    if (i < 2) {
      EXPECT_EQ(part->candidates[i].gain, full->candidates[i].gain);
    } else {
      EXPECT_TRUE(std::isnan(part->candidates[i].gain));
    }
  }
  EXPECT_EQ(part->choice, full->candidates[0].gain >= full->candidates[1].gain ? 0 : 1);
  EXPECT_EQ(part->good_grasps, -1);  // no detection ran
}

// The released code's mesh-free dense render ranks like the fast one and picks the same view;
// it is slower. With the mesh unculled, so that it covers every surface of the field the dense
// render sees (a culled mesh leaves out what no keyframe saw, where the dense render still
// renders the field's invented surfaces: ρ 0.82 on this scene).
TEST(PlanNextDenseTest, NearSurfaceRenderRanksLikeTheDenseReference) {
  SceneConfig config = ToyConfig();
  config.mesh.cull_unobserved = false;
  auto scene = Scene::Create(config, std::make_shared<HeightModel>());
  ASSERT_TRUE(scene.ok()) << scene.status();
  SphereScene sphere;
  for (double a : {0.0, 0.25, -0.25, 0.0}) {
    ASSERT_TRUE((*scene)->Observe(sphere.Render(ViewAt(a), 8)).ok());
  }
  std::vector<planning::CandidateView> candidates;
  for (int k = 0; k < 12; ++k) candidates.push_back({ViewAt(k * 0.5), k});
  PlanOptions fast, dense;
  dense.render = PlanRender::kDense;
  const CameraIntrinsics K = CameraIntrinsics::RealSenseD435();
  auto a = (*scene)->PlanNext(K, candidates, fast);
  auto b = (*scene)->PlanNext(K, candidates, dense);
  ASSERT_TRUE(a.ok() && b.ok());
  const std::vector<double> ga = Gains(*a), gb = Gains(*b);
  auto rho = planning::SpearmanRho(ga, gb);
  ASSERT_TRUE(rho.ok());
  EXPECT_GE(*rho, 0.9);
  EXPECT_EQ(a->choice, b->choice);
  EXPECT_LT(a->render_ms, b->render_ms);

  // The surface-hit render (no volume rendering: the mesh hit refined on the field) ranks
  // alike, less closely (0.84 here: it sees nothing of the field off the mesh), picks the same
  // view and is faster still.
  PlanOptions surface;
  surface.render = PlanRender::kSurface;
  auto c = (*scene)->PlanNext(K, candidates, surface);
  ASSERT_TRUE(c.ok()) << c.status();
  auto rho_surface = planning::SpearmanRho(Gains(*c), gb);
  ASSERT_TRUE(rho_surface.ok());
  EXPECT_GE(*rho_surface, 0.75);
  EXPECT_EQ(c->choice, b->choice);
  EXPECT_LT(c->render_ms, a->render_ms);
}

// Mapper::RenderSurfaceHits: depth at the field's zero crossing next to the mesh (within a few
// mm of the true sphere and table), graspness the head's at that point.
TEST_F(PlanNextTest, SurfaceHitRenderIsTheFieldSurfaceNextToTheMesh) {
  const CameraIntrinsics Kd = *K().Downsampled(8);
  const SE3 T_W_C = ViewAt(0.0);
  const mapping::Mapper& mapper = scene_->mapper();
  auto view = mapper.RenderSurfaceHits(Kd, T_W_C);
  ASSERT_TRUE(view.ok()) << view.status();
  const RgbdFrame truth = SphereScene().Render(T_W_C, 8);
  ASSERT_EQ(truth.depth_m.width(), Kd.width);
  std::vector<float> errors;
  std::vector<Vec3f> surface;
  std::vector<float> grasp;
  for (int v = 0; v < Kd.height; ++v) {
    for (int u = 0; u < Kd.width; ++u) {
      const float z = view->surface_depth_m.at(u, v), z_true = truth.depth_m.at(u, v);
      if (!(z > 0)) continue;
      EXPECT_EQ(view->depth_m.at(u, v), z);
      EXPECT_EQ(view->weight_sum.at(u, v), 1.0f);
      if (z_true > 0) errors.push_back(std::abs(z - z_true));
      const Vec3d p_C((u - Kd.cx) / Kd.fx * z, (v - Kd.cy) / Kd.fy * z, z);
      surface.push_back((T_W_C * p_C).cast<float>());
      grasp.push_back(view->graspness.at(u, v));
    }
  }
  ASSERT_GT(errors.size(), 0.5 * Kd.width * Kd.height);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.003f);
  // The head's graspness and a near-zero TSDF at the pixels' surface points.
  std::vector<float> g_head(surface.size()), sdf(surface.size());
  field::FieldWorkspace ws;
  for (size_t lo = 0; lo < surface.size(); lo += field::kMaxTile) {
    const size_t n = std::min<size_t>(field::kMaxTile, surface.size() - lo);
    mapper.field().Forward(
        absl::MakeConstSpan(surface).subspan(lo, n), field::kGeometry | field::kGraspness, ws,
        {absl::MakeSpan(sdf).subspan(lo, n), {}, absl::MakeSpan(g_head).subspan(lo, n)});
  }
  int near_zero = 0;
  for (size_t i = 0; i < surface.size(); ++i) {
    EXPECT_NEAR(grasp[i], g_head[i], 2e-3f) << i;
    near_zero += std::abs(sdf[i]) < 0.05f;
  }
  EXPECT_GT(near_zero, 0.9 * surface.size());
}

TEST_F(PlanNextTest, SurfaceHitRenderRefusesBadInput) {
  const CameraIntrinsics Kd = *K().Downsampled(8);
  const mapping::Mapper& mapper = scene_->mapper();
  for (mapping::SurfaceHitOptions bad :
       {mapping::SurfaceHitOptions{1, 0.003f}, mapping::SurfaceHitOptions{9, 0.003f},
        mapping::SurfaceHitOptions{2, 0.0f},
        mapping::SurfaceHitOptions{2, std::numeric_limits<float>::quiet_NaN()},
        mapping::SurfaceHitOptions{2, 0.5f}}) {
    auto view = mapper.RenderSurfaceHits(Kd, ViewAt(0.0), bad);
    ASSERT_FALSE(view.ok());
    EXPECT_THAT(std::string(view.status().message()), ::testing::HasSubstr("SurfaceHitOptions"));
  }
  auto fresh = Scene::Create(ToyConfig(), std::make_shared<HeightModel>());
  ASSERT_TRUE(fresh.ok());
  EXPECT_EQ((*fresh)->mapper().RenderSurfaceHits(Kd, ViewAt(0.0)).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

// Every policy: no choice without candidates, the only one for one, a valid maximum for many,
// and the same gains when called again with the same seed.
TEST_F(PlanNextTest, EveryPolicyChoosesValidlyForZeroOneAndManyCandidates) {
  std::vector<planning::CandidateView> many;
  for (int k = 0; k < 6; ++k) many.push_back({ViewAt(k), k});
  for (PlanPolicy policy : kAllPlanPolicies) {
    SCOPED_TRACE(PlanPolicyName(policy));
    EXPECT_EQ(*ParsePlanPolicy(PlanPolicyName(policy)), policy);
    PlanOptions options;
    options.policy = policy;
    options.seed = 11;
    auto none = scene_->PlanNext(K(), {}, options);
    ASSERT_TRUE(none.ok()) << none.status();
    EXPECT_EQ(none->choice, -1);
    auto one =
        scene_->PlanNext(K(), std::vector<planning::CandidateView>{{ViewAt(2.0), 7}}, options);
    ASSERT_TRUE(one.ok()) << one.status();
    EXPECT_EQ(one->choice, 0);
    EXPECT_TRUE(std::isfinite(one->candidates[0].gain));
    auto a = scene_->PlanNext(K(), many, options);
    auto b = scene_->PlanNext(K(), many, options);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_GE(a->choice, 0);
    ASSERT_LT(a->choice, 6);
    for (size_t i = 0; i < many.size(); ++i) {
      EXPECT_LE(a->candidates[i].gain, a->chosen()->gain);
      EXPECT_EQ(a->candidates[i].gain, b->candidates[i].gain);
    }
    EXPECT_EQ(a->choice, b->choice);
  }
}

// The baselines that measure what the views have not constrained prefer the unseen side.
TEST_F(PlanNextTest, CloseLoopAndActiveNerfPreferTheUnseenSide) {
  const std::vector<planning::CandidateView> candidates = {{ViewAt(0.0), 0}, {ViewAt(2.8), 1}};
  for (PlanPolicy policy : {PlanPolicy::kCloseLoop, PlanPolicy::kActiveNerf}) {
    SCOPED_TRACE(PlanPolicyName(policy));
    PlanOptions options;
    options.policy = policy;
    auto plan = scene_->PlanNext(K(), candidates, options);
    ASSERT_TRUE(plan.ok()) << plan.status();
    EXPECT_GT(plan->candidates[1].gain, 1.5 * plan->candidates[0].gain)
        << plan->candidates[0].gain << " vs " << plan->candidates[1].gain;
    EXPECT_EQ(plan->choice, 1);
  }
}

TEST_F(PlanNextTest, StopRuleHintsOnGainAndGrasps) {
  const std::vector<planning::CandidateView> candidates = {{ViewAt(0.0), 0}, {ViewAt(2.8), 1}};
  auto plain = scene_->PlanNext(K(), candidates);
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->stop);
  EXPECT_EQ(plain->good_grasps, -1);  // no detection asked for
  PlanOptions options;
  options.stop.min_gain = 1e6;
  auto low_gain = scene_->PlanNext(K(), candidates, options);
  ASSERT_TRUE(low_gain.ok());
  EXPECT_TRUE(low_gain->stop);
  EXPECT_THAT(low_gain->stop_reason, ::testing::HasSubstr("best gain"));
  options.stop = {.min_grasps = 100000, .min_grasp_score = 0.0, .min_gain = 0};
  auto many_grasps = scene_->PlanNext(K(), candidates, options);
  ASSERT_TRUE(many_grasps.ok());
  EXPECT_FALSE(many_grasps->stop);
  EXPECT_GE(many_grasps->good_grasps, 0);
  EXPECT_GT(many_grasps->detect_ms, 0);
  const int found = many_grasps->good_grasps;
  if (found > 0) {
    options.stop.min_grasps = found;
    auto enough = scene_->PlanNext(K(), candidates, options);
    ASSERT_TRUE(enough.ok());
    EXPECT_TRUE(enough->stop);
    EXPECT_THAT(enough->stop_reason, ::testing::HasSubstr("grasps score"));
  }
  options.stop.min_grasps = -1;
  EXPECT_THAT(scene_->PlanNext(K(), candidates, options).status().message(),
              ::testing::HasSubstr("min_grasps"));
}

// The model sees the 160×90 render at twice its size (the 320×180 it was trained at) by
// default, and the render itself with model_upsample 1; the gain reads its output back at the
// render's size (the left half graspable, so about half the rendered pixels disagree with a
// field whose graspness is near 0 there).
TEST(PlanNextUpsampleTest, TheModelSeesTheRenderAtModelUpsampleTimesItsSize) {
  auto spy = std::make_shared<SpyModel>();
  auto scene = Scene::Create(ToyConfig(), spy);
  ASSERT_TRUE(scene.ok());
  SphereScene sphere;
  ASSERT_TRUE((*scene)->ObserveWithTarget(sphere.Render(ViewAt(0), 8), FloatImage()).ok());
  const std::vector<planning::CandidateView> one = {{ViewAt(0.1), 0}};
  PlanOptions options;
  auto up = (*scene)->PlanNext(CameraIntrinsics::RealSenseD435(), one, options);
  ASSERT_TRUE(up.ok()) << up.status();
  EXPECT_EQ(spy->width.load(), 320);
  EXPECT_EQ(spy->height.load(), 180);
  options.model_upsample = 1;
  auto native = (*scene)->PlanNext(CameraIntrinsics::RealSenseD435(), one, options);
  ASSERT_TRUE(native.ok());
  EXPECT_EQ(spy->width.load(), 160);
  EXPECT_NEAR(up->candidates[0].gain, native->candidates[0].gain, 0.05);
  EXPECT_GT(up->candidates[0].gain, 0.2);
  options.model_upsample = 9;
  EXPECT_THAT(
      (*scene)->PlanNext(CameraIntrinsics::RealSenseD435(), one, options).status().message(),
      ::testing::HasSubstr("model_upsample"));
}

TEST_F(PlanNextTest, BadInputIsRefused) {
  std::vector<planning::CandidateView> bad = {{ViewAt(0), 0}, {ViewAt(1), 1}};
  bad[1].T_W_C.t().y() = std::nan("");
  auto r = scene_->PlanNext(K(), bad);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), ::testing::HasSubstr("candidate 1"));
  PlanOptions options;
  options.downsample = 0;
  EXPECT_THAT(scene_->PlanNext(K(), {}, options).status().message(),
              ::testing::HasSubstr("downsample"));
  auto no_model = Scene::Create(ToyConfig(), nullptr);
  ASSERT_TRUE(no_model.ok());
  EXPECT_EQ((*no_model)->PlanNext(K(), bad).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ((*no_model)->PlanNext(K(), {{ViewAt(0), 0}}).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_FALSE(ParsePlanPolicy("greedy").ok());
  EXPECT_FALSE(ParsePlanRender("sparse").ok());
  EXPECT_EQ(*ParsePlanRender("dense"), PlanRender::kDense);
  EXPECT_EQ(*ParsePlanRender("surface"), PlanRender::kSurface);
  // The policies that read the mesh refuse a scene without one.
  for (PlanPolicy p :
       {PlanPolicy::kAffordance, PlanPolicy::kActiveNerf, PlanPolicy::kWeightEntropy}) {
    PlanOptions o;
    o.policy = p;
    EXPECT_EQ((*no_model)->PlanNext(K(), {{ViewAt(0), 0}}, o).status().code(),
              absl::StatusCode::kFailedPrecondition);
  }
  EXPECT_EQ(*ParsePlanPolicy("random"), PlanPolicy::kRandom);
}

}  // namespace
}  // namespace ngf::scene
