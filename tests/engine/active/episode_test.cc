// RunEpisode on a simulated test scene with a small mapper and 160×90 frames.
#include "ngf/active/episode.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "ngf/graspness/geometric_model.h"
#include "testing/test_paths.h"

namespace ngf::active {
namespace {

EpisodeConfig SmallConfig() {
  EpisodeConfig c;
  c.steps = 3;
  c.all_views_count = 3;
  auto K = CameraIntrinsics::RealSenseD435().Downsampled(8);
  c.sensor.intrinsics = *K;
  c.scene.mapper.first_view_iterations = 20;
  c.scene.mapper.iterations_per_phase = 8;
  c.scene.mapper.rays_per_iteration = 300;
  c.seed = 4;
  return c;
}

class EpisodeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto library = sim::ObjectLibrary::Load(::ngf::testing::ObjectsDir());
    ASSERT_TRUE(library.ok()) << library.status();
    auto model = graspness::GeometricGraspnessModel::Create();
    ASSERT_TRUE(model.ok());
    auto world = EpisodeWorld::Create(
        *library, 100, std::shared_ptr<const graspness::GraspnessModel>(std::move(*model)),
        eval::ContactModel::kMesh);
    ASSERT_TRUE(world.ok()) << world.status();
    world_ = new EpisodeWorld(*std::move(world));
  }
  static void TearDownTestSuite() { delete world_; }
  static EpisodeWorld* world_;
};
EpisodeWorld* EpisodeTest::world_ = nullptr;

// The fields that do not depend on timing.
std::string Outcome(const EpisodeResult& r) {
  std::string s;
  for (const EpisodeStep& st : r.steps) {
    absl::StrAppend(&s, st.step, ":", st.view, ":", st.candidates, ":", st.gain, ":",
                    st.score.graspnet.ap, ":", st.score.grasps, ";");
  }
  return s;
}

TEST_F(EpisodeTest, WalksTheRingWithoutRevisitingAndScoresEveryStep) {
  EXPECT_EQ(world_->split, "test_seen");
  std::vector<int> reported;
  std::unique_ptr<scene::Scene> scene;
  auto r = RunEpisode(
      *world_, {.all_views = false, .plan = scene::PlanPolicy::kGraspnessInconsistency},
      SmallConfig(), [&](const EpisodeStep& s) { reported.push_back(s.step); }, &scene);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->policy, "graspness_inconsistency");
  ASSERT_EQ(r->steps.size(), 4u);
  EXPECT_EQ(reported, (std::vector<int>{0, 1, 2, 3}));
  ASSERT_NE(scene, nullptr);
  EXPECT_EQ(scene->num_views(), 4);
  std::set<int> views;
  for (size_t i = 0; i < r->steps.size(); ++i) {
    const EpisodeStep& s = r->steps[i];
    EXPECT_EQ(s.step, static_cast<int>(i));
    EXPECT_EQ(s.views, static_cast<int>(i) + 1);
    ASSERT_GE(s.view, 0);
    EXPECT_TRUE(views.insert(s.view).second) << "view " << s.view << " revisited";
    EXPECT_EQ(s.camera_W, world_->space->pose(s.view).t());
    EXPECT_GT(s.observe_ms, 0);
    EXPECT_GT(s.score.grasps, 0);
    if (i == 0) {
      EXPECT_EQ(s.view, 0);
      EXPECT_TRUE(std::isnan(s.gain));
      continue;
    }
    EXPECT_GT(s.candidates, 0);
    EXPECT_TRUE(std::isfinite(s.gain));
    EXPECT_GT(s.plan_ms, 0);
    const double d = (s.camera_W - r->steps[i - 1].camera_W).norm();
    EXPECT_NEAR(d, 0.10, 0.01) << "step " << i;
  }
}

TEST_F(EpisodeTest, IdenticalSeedsGiveIdenticalEpisodes) {
  EpisodeConfig config = SmallConfig();
  config.steps = 2;
  for (scene::PlanPolicy p : {scene::PlanPolicy::kRandom, scene::PlanPolicy::kCloseLoop}) {
    SCOPED_TRACE(scene::PlanPolicyName(p));
    const EpisodePolicy policy{.all_views = false, .plan = p};
    auto a = RunEpisode(*world_, policy, config);
    auto b = RunEpisode(*world_, policy, config);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(Outcome(*a), Outcome(*b));
  }
  EpisodeConfig other = config;
  other.seed = 5;
  const EpisodePolicy random{.all_views = false, .plan = scene::PlanPolicy::kRandom};
  auto a = RunEpisode(*world_, random, config);
  auto c = RunEpisode(*world_, random, other);
  ASSERT_TRUE(a.ok() && c.ok());
  EXPECT_NE(Outcome(*a), Outcome(*c));
}

TEST_F(EpisodeTest, AllViewsMapsTheSpreadViewsAndScoresOnce) {
  auto r = RunEpisode(*world_, {.all_views = true}, SmallConfig());
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->policy, "all_views");
  ASSERT_EQ(r->steps.size(), 1u);
  EXPECT_EQ(r->steps[0].step, 3);
  EXPECT_EQ(r->steps[0].views, 3);
  EXPECT_EQ(r->steps[0].view, 2 * world_->space->size() / 3);  // the last of 0, n/3, 2n/3
}

TEST_F(EpisodeTest, BadConfigAndPolicyNamesAreRefused) {
  EpisodeConfig c = SmallConfig();
  c.start_view = 999;
  EXPECT_THAT(RunEpisode(*world_, {}, c).status().message(), ::testing::HasSubstr("start_view"));
  c = SmallConfig();
  c.steps = -1;
  EXPECT_THAT(RunEpisode(*world_, {}, c).status().message(), ::testing::HasSubstr("steps"));
  EXPECT_THAT(ParseEpisodePolicy("greedy").status().message(), ::testing::HasSubstr("greedy"));
  EXPECT_TRUE(ParseEpisodePolicy("all_views")->all_views);
  EXPECT_EQ(AllEpisodePolicies().size(), 7u);
  EXPECT_EQ(AllEpisodePolicies().back().name(), "all_views");
}

}  // namespace
}  // namespace ngf::active
