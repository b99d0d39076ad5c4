#include "ngf/eval/evaluator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "engine/eval/eval_test_util.h"
#include "ngf/grasp/gripper.h"

namespace ngf::eval {
namespace {

using grasp::Grasp;
using grasp::GraspGroup;
using testing::MakeCubeScene;
using testing::TopDownGrasp;

// Fingertips 3 cm above the table, inside the cube; jaws 7 cm apart along x.
Grasp FaceGrasp(double score = 0.9) {
  return TopDownGrasp(Vec3d(0, 0, 0.02), Vec3d(1, 0, 0), 0.07, 0.02, score);
}

absl::StatusOr<FrameEvaluation> EvalOne(const EvalScene& scene, const Grasp& g,
                                        const EvalConfig& config = {}) {
  return EvaluateGrasps(scene, GraspGroup({g}), config);
}

TEST(PrecisionTableTest, DenominatorStaysKWhenFewerGrasps) {
  const std::vector<double> mus = {0.2, 0.4, 0.6, 0.8, 1.0, 1.2};
  // Scores of 3 grasps in rank order: holds at 0.4, fails, holds at 1.2.
  const std::vector<double> t = PrecisionTable({0.4, -1.0, 1.2}, 5, mus);
  ASSERT_EQ(t.size(), 30u);
  auto at = [&](int k, int m) { return t[(k - 1) * 6 + m]; };
  EXPECT_DOUBLE_EQ(at(1, 0), 0.0);  // 0.4 does not hold at 0.2
  EXPECT_DOUBLE_EQ(at(1, 1), 1.0);
  EXPECT_DOUBLE_EQ(at(2, 1), 0.5);
  EXPECT_DOUBLE_EQ(at(3, 5), 2.0 / 3);
  EXPECT_DOUBLE_EQ(at(4, 5), 2.0 / 4);  // past the last grasp: still / k
  EXPECT_DOUBLE_EQ(at(5, 5), 2.0 / 5);
  EXPECT_DOUBLE_EQ(at(5, 4), 1.0 / 5);
}

// (a) One good grasp: precision@1 = 1 at every µ ≥ 0.2, precision@50 = 1/50.
TEST(EvaluatorTest, SingleGoodGraspKeepsDenominatorK) {
  const EvalScene scene = MakeCubeScene();
  auto eval = EvalOne(scene, FaceGrasp());
  ASSERT_TRUE(eval.ok()) << eval.status();
  ASSERT_EQ(eval->grasps.size(), 1u);
  EXPECT_DOUBLE_EQ(eval->grasps[0].friction, 0.2);
  ASSERT_EQ(eval->top_k, 50);
  ASSERT_EQ(eval->precision.size(), 50u * 6u);
  double harmonic = 0;
  for (int k = 1; k <= 50; ++k) harmonic += 1.0 / k;
  for (size_t m = 0; m < 6; ++m) {
    EXPECT_DOUBLE_EQ(eval->Precision(1, m), 1.0) << "mu index " << m;
    EXPECT_DOUBLE_EQ(eval->Precision(2, m), 0.5);
    EXPECT_DOUBLE_EQ(eval->Precision(50, m), 1.0 / 50);
    EXPECT_NEAR(eval->ap_per_mu[m], harmonic / 50, 1e-12);
  }
  EXPECT_NEAR(eval->ap, harmonic / 50, 1e-12);
  EXPECT_NEAR(eval->ap_04(), harmonic / 50, 1e-12);
  EXPECT_NEAR(eval->ap_08(), harmonic / 50, 1e-12);
  EXPECT_EQ(eval->counts.input, 1u);
  EXPECT_EQ(eval->counts.after_nms, 1u);
  EXPECT_EQ(eval->counts.evaluated, 1u);
  EXPECT_EQ(eval->counts.force_closure, 1u);
  EXPECT_EQ(eval->counts.collided, 0u);
  EXPECT_EQ(eval->counts.empty, 0u);
  EXPECT_EQ(eval->grasps[0].object_id, 7);
}

// (b) Face vs edge vs narrow vs empty air.
TEST(EvaluatorTest, CubeGraspOutcomes) {
  const EvalScene scene = MakeCubeScene();

  auto face = EvalOne(scene, FaceGrasp());
  ASSERT_TRUE(face.ok()) << face.status();
  const GraspRecord& f = face->grasps[0];
  EXPECT_FALSE(f.collided);
  EXPECT_FALSE(f.empty);
  EXPECT_GE(f.num_inner_points, grasp::kMinInnerPoints);
  EXPECT_TRUE(f.contacts_found);
  EXPECT_LT(f.required_friction, 0.01);
  EXPECT_DOUBLE_EQ(f.friction, 0.2);

  // Closing axis along the face diagonal, offset 1 cm sideways so the jaws
  // touch two adjacent faces at 45° to the contact line: µ* = tan 45° = 1.
  const Vec3d diag = Vec3d(1, 1, 0).normalized();
  const Vec3d side = Vec3d(-1, 1, 0).normalized();
  auto edge = EvalOne(scene, TopDownGrasp(Vec3d(0, 0, 0.02) + 0.01 * side, diag, 0.1));
  ASSERT_TRUE(edge.ok()) << edge.status();
  const GraspRecord& e = edge->grasps[0];
  EXPECT_FALSE(e.collided);
  EXPECT_FALSE(e.empty);
  EXPECT_TRUE(e.friction == -1.0 || e.friction > f.friction) << e.friction;
  EXPECT_GT(e.friction, 0.8);  // holds only at µ ≥ 1.0
  EXPECT_NEAR(e.required_friction, 1.0, 0.02);
  EXPECT_DOUBLE_EQ(edge->Precision(1, 0), 0.0);  // fails at 0.2 ...
  EXPECT_DOUBLE_EQ(edge->Precision(1, 5), 1.0);  // ... holds at 1.2

  // Jaws 2 cm apart on a 5 cm cube: the fingers are inside it.
  auto narrow = EvalOne(scene, TopDownGrasp(Vec3d(0, 0, 0.02), Vec3d(1, 0, 0), 0.02));
  ASSERT_TRUE(narrow.ok()) << narrow.status();
  EXPECT_TRUE(narrow->grasps[0].collided);
  EXPECT_DOUBLE_EQ(narrow->grasps[0].friction, -1.0);
  EXPECT_EQ(narrow->counts.collided, 1u);
  EXPECT_DOUBLE_EQ(narrow->ap, 0.0);

  // In the air 25 cm away: nothing between the jaws.
  auto air = EvalOne(scene, TopDownGrasp(Vec3d(0.25, 0.1, 0.2), Vec3d(1, 0, 0), 0.07));
  ASSERT_TRUE(air.ok()) << air.status();
  EXPECT_TRUE(air->grasps[0].empty);
  EXPECT_FALSE(air->grasps[0].collided);
  EXPECT_EQ(air->grasps[0].num_inner_points, 0);
  EXPECT_DOUBLE_EQ(air->grasps[0].friction, -1.0);
  EXPECT_EQ(air->counts.empty, 1u);
  EXPECT_DOUBLE_EQ(air->ap, 0.0);

  // Fingertips 5 mm below the table top (depth 6 cm, so the palm is above the
  // cube): the fingers hit the table points.
  auto deep = EvalOne(scene, TopDownGrasp(Vec3d(0, 0, -0.005), Vec3d(1, 0, 0), 0.07, 0.06));
  ASSERT_TRUE(deep.ok()) << deep.status();
  EXPECT_TRUE(deep->grasps[0].collided);
}

// The table matters: without table points the same grasp does not collide.
TEST(EvaluatorTest, TablePointsCauseCollision) {
  static auto cube = testing::MakeTessellatedCube(0.025f, 25);
  EvalSceneOptions no_table;
  no_table.include_table = false;
  auto scene = EvalScene::Create({{7, SE3::Translation(Vec3d(0, 0, 0.025)), cube}}, no_table);
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto deep = EvalOne(*scene, TopDownGrasp(Vec3d(0, 0, -0.005), Vec3d(1, 0, 0), 0.07, 0.06));
  ASSERT_TRUE(deep.ok());
  EXPECT_FALSE(deep->grasps[0].collided);
  EXPECT_FALSE(deep->grasps[0].empty);
}

// (c) Random grasps near real objects are mostly bad.
TEST(EvaluatorTest, RandomGraspsNearSimObjectsScoreLow) {
  auto world = testing::SharedWorld();
  ASSERT_NE(world, nullptr);
  auto scene = EvalScene::FromSimWorld(*world);
  ASSERT_TRUE(scene.ok()) << scene.status();
  ASSERT_GE(scene->num_objects(), 5u);
  double sum = 0;
  for (uint64_t seed : {1, 2, 3}) {
    const GraspGroup grasps = testing::RandomGraspsNearObjects(*scene, 300, seed);
    auto eval = EvaluateGrasps(*scene, grasps);
    ASSERT_TRUE(eval.ok()) << eval.status();
    EXPECT_EQ(eval->counts.input, 300u);
    EXPECT_GT(eval->counts.evaluated, 20u);
    EXPECT_LE(eval->counts.evaluated, 60u);
    EXPECT_LT(eval->ap, 0.1) << FormatEvaluationSummary(*eval);
    sum += eval->ap;
  }
  EXPECT_LT(sum / 3, 0.1);
}

// Sanity of the other direction on a real scene: antipodal grasps built from
// the mesh score far above random ones.
TEST(EvaluatorTest, AntipodalGraspsOnSimObjectsScoreHigh) {
  auto world = testing::SharedWorld();
  ASSERT_NE(world, nullptr);
  auto scene = EvalScene::FromSimWorld(*world);
  ASSERT_TRUE(scene.ok()) << scene.status();
  // Top-down grasps across each object's narrower horizontal side at 60% of
  // its height; keep only those the evaluator can judge.
  GraspGroup grasps;
  double score = 1.0;
  for (const EvalObject& o : scene->objects()) {
    Bounds3d b;
    for (const Vec3d& p : o.points_W) b.Extend(p);
    const Vec3d size = b.Size();
    if (std::min(size.x(), size.y()) > 0.08) continue;
    const Vec3d closing = size.x() < size.y() ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
    const Vec3d c = b.Center();
    const double top = b.max.z();
    const double depth = std::min(0.03, 0.4 * size.z());
    grasps.Add(TopDownGrasp(Vec3d(c.x(), c.y(), top - depth), closing, 0.1, depth, score));
    score -= 0.01;
  }
  ASSERT_GE(grasps.size(), 2u);
  auto eval = EvaluateGrasps(*scene, grasps);
  ASSERT_TRUE(eval.ok()) << eval.status();
  EXPECT_GT(eval->counts.force_closure, 0u) << FormatEvaluationSummary(*eval, 20);
}

// (d) At most 10 (or 5) grasps per object are evaluated.
TEST(EvaluatorTest, PerObjectCap) {
  const EvalScene scene = MakeCubeScene();
  // 24 proper rotations of the cube group (pairwise ≥ 90° apart) at two
  // positions 3.5 cm apart: no two of them suppress each other.
  std::vector<Mat3d> rotations;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms) {
    for (int s = 0; s < 8; ++s) {
      Mat3d R = Mat3d::Zero();
      for (int c = 0; c < 3; ++c) R(p[c], c) = (s >> c & 1) ? -1.0 : 1.0;
      if (R.determinant() > 0) rotations.push_back(R);
    }
  }
  ASSERT_EQ(rotations.size(), 24u);
  GraspGroup grasps;
  for (int i = 0; i < 30; ++i) {
    Grasp g;
    g.R = rotations[i % 24];
    g.t = i < 24 ? Vec3d(0, 0, 0.03) : Vec3d(0.035, 0, 0.03);
    g.width = 0.07;
    g.depth = 0.02;
    g.score = 0.5 + 0.01 * i;
    grasps.Add(g);
  }
  auto full = EvaluateGrasps(scene, grasps);
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_EQ(full->counts.after_nms, 30u);
  EXPECT_EQ(full->counts.evaluated, 10u);
  ASSERT_EQ(full->grasps.size(), 10u);
  // The 10 highest scores, in order.
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(full->grasps[i].input_index, 29 - i);
    EXPECT_DOUBLE_EQ(full->grasps[i].grasp.score, 0.5 + 0.01 * (29 - i));
  }
  auto active = EvaluateGrasps(scene, grasps, EvalConfig::ActiveProtocol());
  ASSERT_TRUE(active.ok()) << active.status();
  EXPECT_EQ(active->counts.evaluated, 5u);
}

// Pooling: min_score = the top_k-th highest of the per-object top lists.
TEST(EvaluatorTest, TopKPoolingAcrossObjects) {
  static auto cube = testing::MakeTessellatedCube(0.025f, 10);
  auto scene = EvalScene::Create({{1, SE3::Translation(Vec3d(-0.2, 0, 0.025)), cube},
                                  {2, SE3::Translation(Vec3d(0.2, 0, 0.025)), cube}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  GraspGroup grasps;
  // 15 grasps along y over object 1 (scores 0.80..0.94) and 8 over object 2
  // (0.10..0.17), 4 cm apart so NMS keeps all.
  for (int i = 0; i < 15; ++i) {
    grasps.Add(TopDownGrasp(Vec3d(-0.2, 0.04 * (i - 7), 0.02), Vec3d(1, 0, 0), 0.07, 0.02,
                            0.80 + 0.01 * i));
  }
  for (int i = 0; i < 8; ++i) {
    grasps.Add(TopDownGrasp(Vec3d(0.2, 0.04 * (i - 3), 0.02), Vec3d(1, 0, 0), 0.07, 0.02,
                            0.10 + 0.01 * i));
  }
  EvalConfig config;
  auto all = EvaluateGrasps(*scene, grasps, config);
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_EQ(all->counts.after_nms, 23u);
  EXPECT_EQ(all->counts.evaluated, 18u);  // 10 (capped) + 8
  config.top_k = 5;
  auto top5 = EvaluateGrasps(*scene, grasps, config);
  ASSERT_TRUE(top5.ok());
  ASSERT_EQ(top5->counts.evaluated, 5u);
  for (const GraspRecord& r : top5->grasps) EXPECT_EQ(r.object_id, 1);
  EXPECT_EQ(top5->precision.size(), 5u * 6u);
  config.top_k = 12;
  auto top12 = EvaluateGrasps(*scene, grasps, config);
  ASSERT_TRUE(top12.ok());
  ASSERT_EQ(top12->counts.evaluated, 12u);  // object 1's 10 + object 2's best 2
  int on2 = 0;
  for (const GraspRecord& r : top12->grasps) on2 += r.object_id == 2;
  EXPECT_EQ(on2, 2);
  // Sorted by predicted score.
  for (size_t i = 1; i < top12->grasps.size(); ++i) {
    EXPECT_GE(top12->grasps[i - 1].grasp.score, top12->grasps[i].grasp.score);
  }
}

// Assignment follows the nearest model point, not column 16.
TEST(EvaluatorTest, AssignsToNearestObjectIgnoringObjectId) {
  static auto cube = testing::MakeTessellatedCube(0.025f, 10);
  auto scene = EvalScene::Create({{1, SE3::Translation(Vec3d(-0.1, 0, 0.025)), cube},
                                  {2, SE3::Translation(Vec3d(0.1, 0, 0.025)), cube}});
  ASSERT_TRUE(scene.ok());
  Grasp g = TopDownGrasp(Vec3d(0.1, 0, 0.02), Vec3d(1, 0, 0), 0.07);
  g.object_id = 1;  // wrong on purpose
  auto eval = EvalOne(*scene, g);
  ASSERT_TRUE(eval.ok());
  EXPECT_EQ(eval->grasps[0].object_id, 2);
  EXPECT_EQ(eval->grasps[0].object_index, 1);
  EXPECT_DOUBLE_EQ(eval->grasps[0].friction, 0.2);
}

// (e) NMS runs before evaluation.
TEST(EvaluatorTest, NmsRemovesDuplicates) {
  const EvalScene scene = MakeCubeScene();
  GraspGroup grasps({FaceGrasp(0.9), FaceGrasp(0.9)});
  auto eval = EvaluateGrasps(scene, grasps);
  ASSERT_TRUE(eval.ok()) << eval.status();
  EXPECT_EQ(eval->counts.input, 2u);
  EXPECT_EQ(eval->counts.after_nms, 1u);
  EXPECT_EQ(eval->counts.evaluated, 1u);
  EXPECT_DOUBLE_EQ(eval->Precision(2, 0), 0.5);
  // The same pose 20° about the approach axis is still suppressed; a second
  // cube-face grasp rotated 90° (closing along y) is not.
  Grasp turned20 = FaceGrasp(0.8);
  const double a = 20.0 * std::numbers::pi / 180;
  turned20 = TopDownGrasp(Vec3d(0, 0, 0.02), Vec3d(std::cos(a), std::sin(a), 0), 0.07, 0.02, 0.8);
  Grasp turned90 = TopDownGrasp(Vec3d(0, 0, 0.02), Vec3d(0, 1, 0), 0.07, 0.02, 0.7);
  auto eval2 = EvaluateGrasps(scene, GraspGroup({FaceGrasp(0.9), turned20, turned90}));
  ASSERT_TRUE(eval2.ok());
  EXPECT_EQ(eval2->counts.after_nms, 2u);
  ASSERT_EQ(eval2->grasps.size(), 2u);
  EXPECT_EQ(eval2->grasps[1].input_index, 2u);
  EXPECT_DOUBLE_EQ(eval2->Precision(2, 0), 1.0);
}

// (f) Input policy.
TEST(EvaluatorTest, WidthsAreClipped) {
  const EvalScene scene = MakeCubeScene();
  auto eval = EvalOne(scene, TopDownGrasp(Vec3d(0, 0, 0.02), Vec3d(1, 0, 0), 0.15));
  ASSERT_TRUE(eval.ok()) << eval.status();
  EXPECT_DOUBLE_EQ(eval->grasps[0].grasp.width, 0.1);
  EXPECT_DOUBLE_EQ(eval->grasps[0].friction, 0.2);
  // A 0.5 m opening clipped to 0.1 m still fits the cube (and does not reach
  // far-away points as it would unclipped).
  auto wide = EvalOne(scene, TopDownGrasp(Vec3d(0, 0, 0.02), Vec3d(1, 0, 0), 0.5));
  ASSERT_TRUE(wide.ok());
  EXPECT_DOUBLE_EQ(wide->grasps[0].grasp.width, 0.1);
}

TEST(EvaluatorTest, RejectsNonFiniteAndNonOrthonormalRows) {
  const EvalScene scene = MakeCubeScene();
  GraspGroup grasps({FaceGrasp(), FaceGrasp(), FaceGrasp(), FaceGrasp()});
  grasps[3].t.y() = std::numeric_limits<double>::quiet_NaN();
  auto eval = EvaluateGrasps(scene, grasps);
  ASSERT_FALSE(eval.ok());
  EXPECT_EQ(eval.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(eval.status().message().find("row 3"), std::string::npos) << eval.status();
  EXPECT_NE(eval.status().message().find("t[1]"), std::string::npos) << eval.status();

  GraspGroup skew({FaceGrasp(), FaceGrasp()});
  skew[1].R(0, 0) = 2.0;
  auto eval2 = EvaluateGrasps(scene, skew);
  ASSERT_FALSE(eval2.ok());
  EXPECT_NE(eval2.status().message().find("row 1"), std::string::npos) << eval2.status();

  GraspGroup score_nan({FaceGrasp()});
  score_nan[0].score = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(EvaluateGrasps(scene, score_nan).ok());
}

TEST(EvaluatorTest, EmptyGroupGivesZeroAp) {
  const EvalScene scene = MakeCubeScene();
  auto eval = EvaluateGrasps(scene, GraspGroup());
  ASSERT_TRUE(eval.ok()) << eval.status();
  EXPECT_DOUBLE_EQ(eval->ap, 0.0);
  EXPECT_DOUBLE_EQ(eval->ap_04(), 0.0);
  EXPECT_DOUBLE_EQ(eval->ap_08(), 0.0);
  EXPECT_EQ(eval->precision.size(), 300u);
  for (double p : eval->precision) EXPECT_EQ(p, 0.0);
  EXPECT_EQ(eval->counts.input, 0u);
  EXPECT_EQ(eval->counts.after_nms, 0u);
  EXPECT_EQ(eval->counts.evaluated, 0u);
  EXPECT_TRUE(eval->grasps.empty());
  // Also for a scene without objects.
  auto none = EvalScene::Create({});
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(EvaluateGrasps(*none, GraspGroup()).ok());
  EXPECT_EQ(EvaluateGrasps(*none, GraspGroup({FaceGrasp()})).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST(EvaluatorTest, ConfigValidation) {
  const EvalScene scene = MakeCubeScene();
  EvalConfig c;
  c.top_k = 0;
  EXPECT_NE(EvaluateGrasps(scene, GraspGroup(), c).status().message().find("top_k"),
            std::string::npos);
  c = EvalConfig();
  c.max_grasps_per_object = 0;
  EXPECT_FALSE(c.Validate().ok());
  c = EvalConfig();
  c.friction_coefficients = {0.4, 0.2};
  EXPECT_NE(c.Validate().message().find("ascending"), std::string::npos);
  c = EvalConfig();
  c.max_width_m = 0;
  EXPECT_FALSE(c.Validate().ok());
  EXPECT_TRUE(EvalConfig().Validate().ok());
  EXPECT_EQ(EvalConfig::ActiveProtocol().max_grasps_per_object, 5);
}

TEST(EvaluatorTest, CustomFrictionListAndApAt) {
  const EvalScene scene = MakeCubeScene();
  EvalConfig c;
  c.friction_coefficients = {0.8};
  auto eval = EvalOne(scene, FaceGrasp(), c);
  ASSERT_TRUE(eval.ok());
  EXPECT_DOUBLE_EQ(eval->grasps[0].friction, 0.8);  // smallest listed µ that holds
  EXPECT_EQ(eval->precision.size(), 50u);
  EXPECT_TRUE(std::isnan(eval->ap_04()));
  EXPECT_GT(eval->ap_08(), 0.0);
}

TEST(EvaluatorTest, AggregateApAveragesFrames) {
  const EvalScene scene = MakeCubeScene();
  auto good = EvalOne(scene, FaceGrasp());
  auto empty = EvaluateGrasps(scene, GraspGroup());
  ASSERT_TRUE(good.ok() && empty.ok());
  std::vector<FrameEvaluation> frames = {*good, *empty};
  auto agg = AggregateAp(frames);
  ASSERT_TRUE(agg.ok()) << agg.status();
  EXPECT_EQ(agg->num_frames, 2u);
  EXPECT_NEAR(agg->ap, good->ap / 2, 1e-12);
  EXPECT_NEAR(agg->ApAt(0.8), good->ap_08() / 2, 1e-12);
  EXPECT_NEAR(agg->precision[0], 0.5, 1e-12);
  EvalConfig c;
  c.top_k = 10;
  auto other = EvalOne(scene, FaceGrasp(), c);
  ASSERT_TRUE(other.ok());
  frames.push_back(*other);
  EXPECT_FALSE(AggregateAp(frames).ok());
  auto none = AggregateAp({});
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->num_frames, 0u);
  EXPECT_EQ(none->ap, 0.0);
}

TEST(EvaluatorTest, JsonAndSummary) {
  const EvalScene scene = MakeCubeScene();
  auto eval = EvaluateGrasps(
      scene, GraspGroup({FaceGrasp(0.9),
                         TopDownGrasp(Vec3d(0.25, 0.1, 0.2), Vec3d(1, 0, 0), 0.07, 0.02, 0.5)}));
  ASSERT_TRUE(eval.ok());
  const io::Json j = FrameEvaluationToJson(*eval);
  auto parsed = io::Json::Parse(j.Dump());
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_NEAR(*parsed->GetNumber("ap"), eval->ap, 1e-15);
  EXPECT_NEAR(*parsed->GetNumber("ap_0.8"), eval->ap_08(), 1e-15);
  auto grasps = parsed->GetArray("grasps");
  ASSERT_TRUE(grasps.ok());
  ASSERT_EQ((*grasps)->size(), 2u);
  EXPECT_EQ(*(**grasps)[0].GetNumber("friction"), 0.2);
  EXPECT_TRUE(*(**grasps)[1].GetBool("empty"));
  EXPECT_TRUE((**grasps)[1].Find("required_friction")->is_null());
  auto precision = parsed->GetArray("precision");
  ASSERT_TRUE(precision.ok());
  EXPECT_EQ((*precision)->size(), 50u);
  const io::Json* counts = parsed->Find("counts");
  ASSERT_NE(counts, nullptr);
  EXPECT_EQ(*counts->GetNumber("evaluated"), 2);
  EXPECT_EQ(*counts->GetNumber("empty"), 1);

  const std::string text = FormatEvaluationSummary(*eval);
  EXPECT_NE(text.find("AP"), std::string::npos);
  EXPECT_NE(text.find("AP0.8"), std::string::npos);
  EXPECT_NE(text.find("2 evaluated"), std::string::npos) << text;
  EXPECT_NE(text.find("empty"), std::string::npos) << text;
  EXPECT_NE(text.find("force closure at mu 0.2"), std::string::npos) << text;
}

// Results do not depend on the order of the input rows (beyond ties).
TEST(EvaluatorTest, InputOrderDoesNotMatter) {
  auto world = testing::SharedWorld();
  ASSERT_NE(world, nullptr);
  auto scene = EvalScene::FromSimWorld(*world);
  ASSERT_TRUE(scene.ok());
  GraspGroup grasps = testing::RandomGraspsNearObjects(*scene, 200, 11);
  GraspGroup reversed(std::vector<Grasp>(grasps.grasps().rbegin(), grasps.grasps().rend()));
  auto a = EvaluateGrasps(*scene, grasps);
  auto b = EvaluateGrasps(*scene, reversed);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->precision, b->precision);
  ASSERT_EQ(a->grasps.size(), b->grasps.size());
  for (size_t i = 0; i < a->grasps.size(); ++i) {
    EXPECT_EQ(a->grasps[i].input_index, 199 - b->grasps[i].input_index);
    EXPECT_EQ(a->grasps[i].friction, b->grasps[i].friction);
  }
}

}  // namespace
}  // namespace ngf::eval
