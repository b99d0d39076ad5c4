// The ground-truth grasps of a scene, used as an oracle detector, score high
// under the evaluator; this ties the label machinery and the AP protocol.
#include <gtest/gtest.h>

#include "eval_test_util.h"
#include "ngf/eval/evaluator.h"
#include "ngf/sim/ground_truth.h"

namespace ngf::eval {
namespace {

TEST(GroundTruthApTest, OracleGraspsReachHighAp) {
  auto world = testing::SharedWorld();
  ASSERT_NE(world, nullptr);
  sim::GroundTruthConfig cfg;
  cfg.cache_dir = ngf::testing::MakeTempDir();
  cfg.label_params.max_points = 60;
  auto gt = sim::SceneGroundTruth::Build(*world, cfg);
  ASSERT_TRUE(gt.ok()) << gt.status();
  auto scene = EvalScene::FromSimWorld(*world);
  ASSERT_TRUE(scene.ok()) << scene.status();
  for (bool active : {false, true}) {
    EvalConfig config = active ? EvalConfig::ActiveProtocol() : EvalConfig();
    const grasp::GraspGroup oracle = (*gt)->GroundTruthGrasps(0.8, 300);
    ASSERT_GT(oracle.size(), 50u);
    auto result = EvaluateGrasps(*scene, oracle, config);
    ASSERT_TRUE(result.ok()) << result.status();
    std::cout << (active ? "active protocol" : "graspnetAPI protocol") << ": AP " << result->ap
              << " AP0.8 " << result->ap_08() << " AP0.4 " << result->ap_04() << "\n";
    EXPECT_GE(result->ap, 0.6);
  }
}

}  // namespace
}  // namespace ngf::eval
