#include "graspness/depth_geometry.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "ngf/core/status.h"

namespace ngf::graspness::internal {

absl::StatusOr<DepthCloud> BackprojectDepth(const RgbdFrame& frame) {
  DepthCloud c;
  c.width = frame.intrinsics.width;
  c.height = frame.intrinsics.height;
  c.points_C.resize(static_cast<size_t>(c.width) * c.height, Vec3f::Zero());
  c.valid.resize(c.points_C.size(), 0);
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      const float z = frame.depth_m.at(u, v);
      if (!std::isfinite(z) || z < 0) {
        return InvalidArgument("graspness input: depth at pixel (", u, ", ", v, ") is ", z,
                               ": must be finite and >= 0");
      }
    }
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, c.height), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      for (int u = 0; u < c.width; ++u) {
        const float z = frame.depth_m.at(u, v);
        if (z == 0) continue;
        c.points_C[c.Index(u, v)] = frame.intrinsics.Backproject(u, v, z).cast<float>();
        c.valid[c.Index(u, v)] = 1;
      }
    }
  });
  return c;
}

int SupportPx(const NormalOptions& options, const CameraIntrinsics& K, float z) {
  const double r = std::round(options.support_radius_m * 0.5 * (K.fx + K.fy) / z);
  return static_cast<int>(std::clamp(r, 1.0, 8.0));
}

namespace {

// The four neighbours one support radius away (left, right, up, down), when all exist, have
// depth and lie on the same surface.
bool SupportNeighbours(const DepthCloud& c, int u, int v, int r, double max_step_m, int out[4]) {
  const int du[4] = {-r, r, 0, 0}, dv[4] = {0, 0, -r, r};
  const float z = c.points_C[c.Index(u, v)].z();
  for (int k = 0; k < 4; ++k) {
    const int un = u + du[k], vn = v + dv[k];
    if (un < 0 || vn < 0 || un >= c.width || vn >= c.height) return false;
    const int i = c.Index(un, vn);
    if (!c.valid[i] || std::abs(c.points_C[i].z() - z) > max_step_m) return false;
    out[k] = i;
  }
  return true;
}

}  // namespace

std::vector<Vec3f> DepthNormals(const DepthCloud& c, const NormalOptions& options,
                                const CameraIntrinsics& K, std::vector<int>* radius_px) {
  std::vector<Vec3f> normals(c.points_C.size(), Vec3f::Zero());
  radius_px->assign(c.points_C.size(), 0);
  // Rows in parallel: every pixel reads the cloud and writes only its own outputs.
  tbb::parallel_for(tbb::blocked_range<int>(0, c.height), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      for (int u = 0; u < c.width; ++u) {
        const int i = c.Index(u, v);
        if (!c.valid[i]) continue;
        const int r = SupportPx(options, K, c.points_C[i].z());
        (*radius_px)[i] = r;
        int nb[4];
        if (!SupportNeighbours(c, u, v, r, options.max_step_m, nb)) continue;
        Vec3f n =
            (c.points_C[nb[1]] - c.points_C[nb[0]]).cross(c.points_C[nb[3]] - c.points_C[nb[2]]);
        const float len = n.norm();
        if (!(len > 0)) continue;
        n /= len;
        if (n.dot(c.points_C[i]) > 0) n = -n;
        normals[i] = n;
      }
    }
  });
  return normals;
}

}  // namespace ngf::graspness::internal
