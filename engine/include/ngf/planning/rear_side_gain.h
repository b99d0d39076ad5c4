// The close-loop NBV baseline's information gain (Breyer et al., IROS 2022; reference
// baselines_objects.md §1.3) on a voxel grid of the field's TSDF: how many observed voxels
// just behind surfaces seen from other directions a candidate view's rays would reach before
// they meet a front surface.
//
// The grid holds, per voxel, the TSDF in units of the truncation where the voxel is observed and
// inside the band (−0.98 ≤ s < 0.98), and −1 for unknown, far free or deep voxels (the encoding
// active_grasp's grid has after Open3D). RearSideGain marches each ray of the camera (K, T_W_C;
// the pixel centres, unit directions) from the camera centre to the farthest grid corner in
// steps of √3·voxel, skipping points outside the grid; a ray stops at the first sign change
// between two observed values (the previous one > −1), otherwise it records the voxel and keeps
// its value. The gain is the number of distinct recorded voxels with −1 < s < 0.
//
// Frames: W, metres. Thread safety: pure functions; a VoxelTsdf is a plain value.
#ifndef NGF_PLANNING_REAR_SIDE_GAIN_H_
#define NGF_PLANNING_REAR_SIDE_GAIN_H_

#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/bounds.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"
#include "ngf/core/types.h"

namespace ngf::planning {

struct VoxelTsdf {
  Vec3f origin_W = Vec3f::Zero();  // the min corner of voxel (0, 0, 0)
  float voxel_m = 0.0075f;
  Vec3i dims = Vec3i::Zero();
  std::vector<float> value;  // x fastest, then y, then z; see above

  // Voxel centre of (x, y, z).
  Vec3f Center(int x, int y, int z) const {
    return origin_W + voxel_m * Vec3f(x + 0.5f, y + 0.5f, z + 0.5f);
  }
  size_t Index(int x, int y, int z) const {
    return (static_cast<size_t>(z) * dims.y() + y) * dims.x() + x;
  }
  // InvalidArgument for a non-positive voxel, empty dims or a value count that does not match.
  absl::Status Validate() const;
};

// The number of rear-side voxels the camera's rays reach (see above). The errors of
// VoxelTsdf::Validate and of invalid intrinsics or a non-rigid pose.
absl::StatusOr<double> RearSideGain(const VoxelTsdf& grid, const CameraIntrinsics& K,
                                    const SE3& T_W_C);

}  // namespace ngf::planning

#endif  // NGF_PLANNING_REAR_SIDE_GAIN_H_
