#include "ngf/planning/rear_side_gain.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "ngf/core/status.h"

namespace ngf::planning {

absl::Status VoxelTsdf::Validate() const {
  if (!(voxel_m > 0) || !std::isfinite(voxel_m)) {
    return InvalidArgument("VoxelTsdf.voxel_m = ", voxel_m, " must be finite and > 0");
  }
  if (dims.minCoeff() <= 0) {
    return InvalidArgument("VoxelTsdf.dims = ", dims.x(), "x", dims.y(), "x", dims.z(),
                           " must be positive");
  }
  const size_t n = static_cast<size_t>(dims.x()) * dims.y() * dims.z();
  if (value.size() != n) {
    return InvalidArgument("VoxelTsdf.value has ", value.size(), " values for ", n, " voxels");
  }
  return absl::OkStatus();
}

absl::StatusOr<double> RearSideGain(const VoxelTsdf& grid, const CameraIntrinsics& K,
                                    const SE3& T_W_C) {
  NGF_RETURN_IF_ERROR(grid.Validate());
  NGF_RETURN_IF_ERROR(K.Validate());
  if (auto pose = SE3::FromMatrix(T_W_C.matrix()); !pose.ok()) {
    return Annotate(pose.status(), "rear-side gain T_W_C");
  }
  const Vec3d origin = T_W_C.t();
  double t_max = 0;
  for (int c = 0; c < 8; ++c) {
    const Vec3f corner = grid.origin_W + grid.voxel_m * Vec3f((c & 1) ? grid.dims.x() : 0,
                                                              (c & 2) ? grid.dims.y() : 0,
                                                              (c & 4) ? grid.dims.z() : 0);
    t_max = std::max(t_max, (corner.cast<double>() - origin).norm());
  }
  const double step = std::sqrt(3.0) * grid.voxel_m;
  std::vector<uint8_t> recorded(grid.value.size(), 0);
  double gain = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const Vec3d dir = T_W_C.Rotate(K.RayDirection(u, v)).normalized();
      float prev = -1.0f;
      for (double t = 0; t < t_max; t += step) {
        const Vec3d p = origin + t * dir;
        const Vec3d g = (p - grid.origin_W.cast<double>()) / grid.voxel_m;
        const int x = static_cast<int>(std::floor(g.x())), y = static_cast<int>(std::floor(g.y())),
                  z = static_cast<int>(std::floor(g.z()));
        if (x < 0 || y < 0 || z < 0 || x >= grid.dims.x() || y >= grid.dims.y() ||
            z >= grid.dims.z()) {
          continue;
        }
        const size_t i = grid.Index(x, y, z);
        const float s = grid.value[i];
        if (s * prev < 0 && prev > -1.0f) break;  // a front surface between observed values
        if (!recorded[i]) {
          recorded[i] = 1;
          if (s > -1.0f && s < 0.0f) gain += 1;
        }
        prev = s;
      }
    }
  }
  return gain;
}

}  // namespace ngf::planning
