#include "ngf/core/intrinsics.h"

#include <gtest/gtest.h>

namespace ngf {
namespace {

TEST(IntrinsicsTest, ProjectBackprojectRoundTrip) {
  const CameraIntrinsics in = CameraIntrinsics::RealSenseD435();
  ASSERT_TRUE(in.Validate().ok());
  for (double u : {0.0, 100.5, 651.32, 1279.0}) {
    for (double v : {0.0, 349.62, 719.0}) {
      for (double z : {0.2, 0.45, 1.3}) {
        const Vec3d p = in.Backproject(u, v, z);
        EXPECT_DOUBLE_EQ(p.z(), z);
        Vec2d uv;
        ASSERT_TRUE(in.Project(p, &uv));
        EXPECT_NEAR(uv.x(), u, 1e-9);
        EXPECT_NEAR(uv.y(), v, 1e-9);
      }
    }
  }
  Vec2d uv;
  EXPECT_FALSE(in.Project(Vec3d(0, 0, -1), &uv));
}

TEST(IntrinsicsTest, RayDirectionHasUnitZAndPassesThroughPixel) {
  const CameraIntrinsics in = CameraIntrinsics::RealSenseD435();
  const Vec3d d = in.RayDirection(10, 20);
  EXPECT_DOUBLE_EQ(d.z(), 1.0);
  Vec2d uv;
  ASSERT_TRUE(in.Project(d * 0.7, &uv));
  EXPECT_NEAR(uv.x(), 10, 1e-9);
  EXPECT_NEAR(uv.y(), 20, 1e-9);
}

TEST(IntrinsicsTest, DownsamplingPreservesPixelCentres) {
  const CameraIntrinsics in = CameraIntrinsics::RealSenseD435();
  auto d8 = in.Downsampled(8);
  ASSERT_TRUE(d8.ok());
  EXPECT_EQ(d8->width, 160);
  EXPECT_EQ(d8->height, 90);
  // The coarse pixel (i, j) covers fine pixels 8i..8i+7; its centre is the
  // fine coordinate 8i + 3.5. Both must see the same camera ray.
  for (int i : {0, 17, 159}) {
    for (int j : {0, 44, 89}) {
      const Vec3d coarse = d8->RayDirection(i, j);
      const Vec3d fine = in.RayDirection(8 * i + 3.5, 8 * j + 3.5);
      EXPECT_LT((coarse - fine).norm(), 1e-12);
    }
  }
  auto d1 = in.Downsampled(1);
  ASSERT_TRUE(d1.ok());
  EXPECT_EQ(*d1, in);
}

TEST(IntrinsicsTest, RejectsBadValues) {
  CameraIntrinsics in = CameraIntrinsics::RealSenseD435();
  in.fx = -1;
  auto st = in.Validate();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("fx"), std::string::npos);
  in = CameraIntrinsics::RealSenseD435();
  in.width = 0;
  EXPECT_NE(in.Validate().message().find("width"), std::string::npos);
  EXPECT_FALSE(CameraIntrinsics::RealSenseD435().Downsampled(0).ok());
  EXPECT_FALSE(CameraIntrinsics::RealSenseD435().Downsampled(2000).ok());
}

TEST(IntrinsicsTest, KRoundTrip) {
  const CameraIntrinsics in = CameraIntrinsics::RealSenseD435();
  auto back = CameraIntrinsics::FromK(in.K(), in.width, in.height);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, in);
  Mat3d bad = in.K();
  bad(2, 2) = 2;
  EXPECT_FALSE(CameraIntrinsics::FromK(bad, 10, 10).ok());
}

}  // namespace
}  // namespace ngf
