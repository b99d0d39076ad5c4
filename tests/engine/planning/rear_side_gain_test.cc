#include "ngf/planning/rear_side_gain.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ngf::planning {
namespace {

// A 20 cm cube of 1 cm voxels: observed free space above z = 10 cm (s = 0.5), an observed band
// just below it (s = −0.5, 3 voxels thick: what views from above saw behind the surface), unknown
// (−1) deeper.
VoxelTsdf Slab() {
  VoxelTsdf g;
  g.origin_W = Vec3f(-0.1f, -0.1f, 0.0f);
  g.voxel_m = 0.01f;
  g.dims = Vec3i(20, 20, 20);
  g.value.assign(20 * 20 * 20, -1.0f);
  for (int z = 0; z < 20; ++z) {
    for (int y = 0; y < 20; ++y) {
      for (int x = 0; x < 20; ++x) {
        if (z >= 10) {
          g.value[g.Index(x, y, z)] = 0.5f;
        } else if (z >= 7) {
          g.value[g.Index(x, y, z)] = -0.5f;
        }
      }
    }
  }
  return g;
}

TEST(RearSideGainTest, ViewsFromTheSeenSideStopAtTheSurfaceAndFromBelowCountTheBand) {
  const VoxelTsdf g = Slab();
  const CameraIntrinsics K = *CameraIntrinsics::RealSenseD435().Downsampled(40);
  auto above = RearSideGain(g, K, LookAt(Vec3d(0, 0, 0.5), Vec3d(0, 0, 0), Vec3d::UnitY()));
  auto below = RearSideGain(g, K, LookAt(Vec3d(0, 0, -0.5), Vec3d(0, 0, 0), Vec3d::UnitY()));
  ASSERT_TRUE(above.ok() && below.ok()) << above.status() << below.status();
  EXPECT_EQ(*above, 0);  // every ray meets + then −: a front surface
  EXPECT_GT(*below, 50);
  // Counted once each, however many rays pass: at most the band's 20×20×3 voxels.
  EXPECT_LE(*below, 1200);
  auto finer = RearSideGain(g, *CameraIntrinsics::RealSenseD435().Downsampled(20),
                            LookAt(Vec3d(0, 0, -0.5), Vec3d(0, 0, 0), Vec3d::UnitY()));
  ASSERT_TRUE(finer.ok());
  EXPECT_GE(*finer, *below);
  EXPECT_LE(*finer, 1200);
}

TEST(RearSideGainTest, BadGridsAndPosesAreRefused) {
  VoxelTsdf g = Slab();
  g.value.pop_back();
  const CameraIntrinsics K = *CameraIntrinsics::RealSenseD435().Downsampled(40);
  EXPECT_THAT(RearSideGain(g, K, SE3()).status().message(), ::testing::HasSubstr("value has"));
  g = Slab();
  g.voxel_m = 0;
  EXPECT_THAT(RearSideGain(g, K, SE3()).status().message(), ::testing::HasSubstr("voxel_m"));
  SE3 bad;
  bad.t().x() = std::nan("");
  EXPECT_FALSE(RearSideGain(Slab(), K, bad).ok());
}

}  // namespace
}  // namespace ngf::planning
