#include "ngf/core/se3.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ngf {
namespace {

SE3 SomePose() {
  return SE3(Quatd(Eigen::AngleAxisd(0.7, Vec3d(1, 2, 3).normalized())), Vec3d(0.1, -0.2, 0.3));
}

TEST(SE3Test, InverseComposesToIdentity) {
  const SE3 T = SomePose();
  EXPECT_LT((T * T.inverse()).MaxAbsDiff(SE3::Identity()), 1e-12);
  EXPECT_LT((T.inverse() * T).MaxAbsDiff(SE3::Identity()), 1e-12);
}

TEST(SE3Test, CompositionMatchesMatrices) {
  const SE3 A = SomePose();
  const SE3 B = SE3(Quatd(Eigen::AngleAxisd(-1.1, Vec3d::UnitY())), Vec3d(1, 0, 0));
  EXPECT_LT(((A * B).matrix() - A.matrix() * B.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  const Vec3d p(0.3, 0.4, 0.5);
  EXPECT_LT(((A * B) * p - A * (B * p)).norm(), 1e-12);
}

TEST(SE3Test, FromMatrixAcceptsRigid) {
  const SE3 T = SomePose();
  auto back = SE3::FromMatrix(T.matrix());
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_LT(back->MaxAbsDiff(T), 1e-12);
}

TEST(SE3Test, FromMatrixRejectsNonRigidNaNAndBadLastRow) {
  Mat4d m = SomePose().matrix();
  m(0, 0) *= 1.5;
  auto scaled = SE3::FromMatrix(m);
  ASSERT_FALSE(scaled.ok());
  EXPECT_NE(scaled.status().message().find("orthonormal"), std::string::npos);

  m = SomePose().matrix();
  m(1, 3) = std::nan("");
  auto nan = SE3::FromMatrix(m);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("(1,3)"), std::string::npos) << nan.status();

  m = SomePose().matrix();
  m(3, 0) = 0.5;
  EXPECT_FALSE(SE3::FromMatrix(m).ok());

  Mat4d reflect = Mat4d::Identity();
  reflect(2, 2) = -1;
  auto refl = SE3::FromMatrix(reflect);
  ASSERT_FALSE(refl.ok());
  EXPECT_NE(refl.status().message().find("determinant"), std::string::npos);
}

TEST(SE3Test, LookAtPointsOpticalAxisAtTarget) {
  const Vec3d eye(0.3, -0.2, 0.4), target(0, 0, 0.05);
  const SE3 T_W_C = LookAt(eye, target);
  const Vec3d z = T_W_C.R().col(2);
  EXPECT_LT((z - (target - eye).normalized()).norm(), 1e-12);
  // Image "down" (camera +y) points downward in the world.
  EXPECT_LT(T_W_C.R().col(1).z(), 0.0);
  EXPECT_NEAR(T_W_C.R().determinant(), 1.0, 1e-12);
  // The target projects onto the optical axis.
  const Vec3d p_C = T_W_C.inverse() * target;
  EXPECT_NEAR(p_C.x(), 0.0, 1e-12);
  EXPECT_NEAR(p_C.y(), 0.0, 1e-12);
  EXPECT_GT(p_C.z(), 0.0);
}

}  // namespace
}  // namespace ngf
