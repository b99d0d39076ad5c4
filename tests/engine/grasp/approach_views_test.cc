#include "ngf/grasp/approach_views.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "ngf/core/random.h"

namespace ngf::grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(ApproachViewsTest, CountAndUnitLength) {
  const std::vector<Vec3d>& views = TemplateViews();
  ASSERT_EQ(views.size(), 300u);
  for (const Vec3d& v : views) EXPECT_NEAR(v.norm(), 1.0, 1e-12);
  EXPECT_EQ(GenerateApproachViews(0).size(), 0u);
  EXPECT_EQ(GenerateApproachViews(7).size(), 7u);
}

TEST(ApproachViewsTest, FirstAndLastValuesByHand) {
  const std::vector<Vec3d>& v = TemplateViews();
  // i = 0: z = 1/300 − 1 = −299/300; r = √(1 − z²) = √599/300; angle 0.
  const double r0 = std::sqrt(599.0) / 300.0;  // 0.0815815883...
  EXPECT_NEAR(v[0].z(), -299.0 / 300.0, 1e-15);
  EXPECT_NEAR(v[0].x(), 0.0815815883368026, 1e-12);
  EXPECT_NEAR(v[0].x(), r0, 1e-15);
  EXPECT_NEAR(v[0].y(), 0.0, 1e-15);
  // i = 1: z = 3/300 − 1 = −0.99; r = √0.0199 = 0.1410673598;
  // angle = 2π·φ = 3.8832220775 rad → cos = −0.7373688780, sin = −0.6754902942.
  EXPECT_NEAR(v[1].z(), -0.99, 1e-15);
  EXPECT_NEAR(v[1].x(), -0.1040186808, 1e-9);
  EXPECT_NEAR(v[1].y(), -0.0952896324, 1e-9);
  // i = 299: z = 599/300 − 1 = 299/300; r = √599/300;
  // 299·φ = 184.7921626362 turns → fraction 0.7921626362 → angle 4.9772949 rad:
  // cos = 0.2618290, sin = −0.9651143.
  EXPECT_NEAR(v[299].z(), 299.0 / 300.0, 1e-15);
  EXPECT_NEAR(v[299].x(), 0.021360333329437, 1e-9);
  EXPECT_NEAR(v[299].y(), -0.07873558100129249, 1e-9);
}

TEST(ApproachViewsTest, ViewsCoverSphereEvenly) {
  // Fibonacci spacing: every view's nearest neighbour is ~0.2 rad away
  // (√(4π/300) ≈ 0.205); none are duplicated.
  const std::vector<Vec3d>& v = TemplateViews();
  for (size_t i = 0; i < v.size(); ++i) {
    double best = 10;
    for (size_t j = 0; j < v.size(); ++j) {
      if (j != i) best = std::min(best, (v[i] - v[j]).norm());
    }
    EXPECT_GT(best, 0.1) << i;
    EXPECT_LT(best, 0.3) << i;
  }
}

void ExpectRotation(const Mat3d& R) {
  EXPECT_LT((R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
}

TEST(ViewpointToMatrixTest, OrthonormalWithApproachAlongTowards) {
  Rng rng(1);
  for (int i = 0; i < 200; ++i) {
    const Vec3d towards(rng.Normal(), rng.Normal(), rng.Normal());
    const double angle = rng.Uniform(-kPi, kPi);
    const Mat3d R = ViewpointToMatrix(towards * 3.0, angle);
    ExpectRotation(R);
    EXPECT_LT((R.col(0) - towards.normalized()).norm(), 1e-12);
  }
}

TEST(ViewpointToMatrixTest, AngleZeroByHand) {
  // towards = +x: y = normalize([0, 1, 0]) = +y, z = +z → identity.
  EXPECT_LT((ViewpointToMatrix(Vec3d(2, 0, 0), 0.0) - Mat3d::Identity()).cwiseAbs().maxCoeff(),
            1e-15);
  // towards = +y: y = normalize([−1, 0, 0]), z = y_axis × (−x) = +z.
  Mat3d expected;
  expected << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_LT((ViewpointToMatrix(Vec3d(0, 1, 0), 0.0) - expected).cwiseAbs().maxCoeff(), 1e-15);
  // Straight down (−z, the typical top grasp): [−x_y, x_x, 0] is zero → y = [0,1,0],
  // z = (−z) × y = +x.
  expected << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  EXPECT_LT((ViewpointToMatrix(Vec3d(0, 0, -1), 0.0) - expected).cwiseAbs().maxCoeff(), 1e-15);
  ExpectRotation(ViewpointToMatrix(Vec3d(0, 0, 1), 0.4));
  // Tiny horizontal component: no underflow, still a rotation.
  ExpectRotation(ViewpointToMatrix(Vec3d(1e-200, 0, 1), 0.4));
}

TEST(ViewpointToMatrixTest, AngleRotatesAboutApproach) {
  const Vec3d towards(0.3, -0.5, 0.8);
  const Mat3d R0 = ViewpointToMatrix(towards, 0.0);
  for (double angle : {0.1, kPi / 12, kPi / 2, 2.0, -1.0}) {
    const Mat3d R = ViewpointToMatrix(towards, angle);
    // R = R0 · Rx(angle).
    const Mat3d Rx = Eigen::AngleAxisd(angle, Vec3d::UnitX()).toRotationMatrix();
    EXPECT_LT((R - R0 * Rx).cwiseAbs().maxCoeff(), 1e-12) << angle;
    // Equivalently a world rotation about the approach axis.
    const Mat3d about = Eigen::AngleAxisd(angle, towards.normalized()).toRotationMatrix();
    EXPECT_LT((R - about * R0).cwiseAbs().maxCoeff(), 1e-12) << angle;
    EXPECT_LT((R.col(0) - R0.col(0)).norm(), 1e-15);
    EXPECT_NEAR(std::acos(std::clamp(R.col(1).dot(R0.col(1)), -1.0, 1.0)), std::abs(angle), 1e-9);
  }
}

TEST(LabelGridTest, Constants) {
  EXPECT_EQ(kNumGraspsPerPoint, 14400);
  EXPECT_DOUBLE_EQ(InPlaneAngle(0), 0.0);
  EXPECT_DOUBLE_EQ(InPlaneAngle(11), 11 * kPi / 12);  // 165°
  EXPECT_DOUBLE_EQ(GraspDepth(0), 0.01);
  EXPECT_DOUBLE_EQ(GraspDepth(3), 0.04);
}

TEST(LabelGridTest, FlatIndexRoundTripAndOrder) {
  std::set<int> seen;
  int expected_flat = 0;
  for (int v = 0; v < kNumApproachViews; ++v) {
    for (int a = 0; a < kNumInPlaneAngles; ++a) {
      for (int d = 0; d < kNumGraspDepths; ++d) {
        const int flat = FlatLabelIndex(v, a, d);
        EXPECT_EQ(flat, expected_flat++);  // C order of (300, 12, 4)
        const LabelIndex idx = UnflattenLabelIndex(flat);
        EXPECT_EQ(idx, (LabelIndex{v, a, d}));
        seen.insert(flat);
      }
    }
  }
  EXPECT_EQ(seen.size(), 14400u);
  // GSNet decoding of a per-view (angle, depth) bin: angle = (i/4)·π/12, depth = (i%4+1)·0.01.
  const LabelIndex idx = UnflattenLabelIndex(FlatLabelIndex(17, 7, 2));
  EXPECT_EQ(FlatLabelIndex(idx) % kNumGraspsPerView, 7 * 4 + 2);
  EXPECT_EQ(FlatLabelIndex(idx), 17 * 48 + 30);
}

TEST(NearestViewTest, ReturnsSelfAndBruteForceNearest) {
  const std::vector<Vec3d>& views = TemplateViews();
  for (int i = 0; i < kNumApproachViews; ++i) {
    EXPECT_EQ(NearestTemplateView(views[i]), i);
    EXPECT_EQ(NearestTemplateView(views[i] * 5.0), i);  // scale-invariant
  }
  Rng rng(3);
  for (int k = 0; k < 500; ++k) {
    const Vec3d d = Vec3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
    int best = 0;
    for (int i = 1; i < kNumApproachViews; ++i) {
      if ((views[i] - d).norm() < (views[best] - d).norm()) best = i;
    }
    const int got = NearestTemplateView(d);
    EXPECT_NEAR((views[got] - d).norm(), (views[best] - d).norm(), 1e-12);
  }
  EXPECT_EQ(NearestView({}, Vec3d(1, 0, 0)), -1);
  EXPECT_EQ(NearestTemplateView(Vec3d::Zero()), 0);
  // −z is closest to view 0 (z = −0.9967), +z to view 299.
  EXPECT_EQ(NearestTemplateView(Vec3d(0, 0, -1)), 0);
  EXPECT_EQ(NearestTemplateView(Vec3d(0, 0, 1)), 299);
}

}  // namespace
}  // namespace ngf::grasp
