#include "ngf/graspness/geometric_model.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "ngf/core/status.h"

namespace ngf::graspness {
namespace {

// Points of the frame in the camera frame; valid[i] where the depth is > 0.
struct Cloud {
  int width = 0, height = 0;
  std::vector<Vec3f> points_C;
  std::vector<uint8_t> valid;
  int Index(int u, int v) const { return v * width + u; }
};

absl::StatusOr<Cloud> Backproject(const RgbdFrame& frame) {
  Cloud c;
  c.width = frame.intrinsics.width;
  c.height = frame.intrinsics.height;
  c.points_C.resize(static_cast<size_t>(c.width) * c.height, Vec3f::Zero());
  c.valid.resize(c.points_C.size(), 0);
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      const float z = frame.depth_m.at(u, v);
      if (!std::isfinite(z) || z < 0) {
        return InvalidArgument("geometric graspness: depth at pixel (", u, ", ", v, ") is ", z,
                               ": must be finite and >= 0");
      }
      if (z == 0) continue;
      c.points_C[c.Index(u, v)] = frame.intrinsics.Backproject(u, v, z).cast<float>();
      c.valid[c.Index(u, v)] = 1;
    }
  }
  return c;
}

// The support radius in pixels of a point at depth z (1–8 px).
int SupportPx(const GeometricGraspnessConfig& config, const CameraIntrinsics& K, float z) {
  const double r = std::round(config.support_radius_m * 0.5 * (K.fx + K.fy) / z);
  return static_cast<int>(std::clamp(r, 1.0, 8.0));
}

// The four neighbours one support radius away (left, right, up, down), when all exist, have
// depth and lie on the same surface (depth step ≤ max_step_m).
bool Neighbours(const Cloud& c, int u, int v, int r, double max_step_m, int out[4]) {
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

// Unit normals facing the camera; zero where the support crosses a discontinuity.
std::vector<Vec3f> Normals(const Cloud& c, const GeometricGraspnessConfig& config,
                           const CameraIntrinsics& K, std::vector<int>* radius_px) {
  std::vector<Vec3f> normals(c.points_C.size(), Vec3f::Zero());
  radius_px->assign(c.points_C.size(), 0);
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      const int i = c.Index(u, v);
      if (!c.valid[i]) continue;
      const int r = SupportPx(config, K, c.points_C[i].z());
      (*radius_px)[i] = r;
      int nb[4];
      if (!Neighbours(c, u, v, r, config.max_step_m, nb)) continue;
      Vec3f n =
          (c.points_C[nb[1]] - c.points_C[nb[0]]).cross(c.points_C[nb[3]] - c.points_C[nb[2]]);
      const float len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      if (n.dot(c.points_C[i]) > 0) n = -n;
      normals[i] = n;
    }
  }
  return normals;
}

}  // namespace

absl::Status GeometricGraspnessConfig::Validate() const {
  auto in = [](double x, double lo, double hi) { return std::isfinite(x) && x >= lo && x <= hi; };
  if (!in(min_height_m, 0, 1) || !in(full_height_m, 0, 1) || !(min_height_m < full_height_m)) {
    return InvalidArgument("GeometricGraspnessConfig: min_height_m=", min_height_m,
                           " and full_height_m=", full_height_m,
                           " must satisfy 0 <= min_height_m < full_height_m <= 1");
  }
  if (!in(support_radius_m, 0, 0.1) || support_radius_m == 0) {
    return InvalidArgument("GeometricGraspnessConfig.support_radius_m=", support_radius_m,
                           ": must be in (0, 0.1]");
  }
  if (!in(max_step_m, 0, 1) || max_step_m == 0) {
    return InvalidArgument("GeometricGraspnessConfig.max_step_m=", max_step_m,
                           ": must be in (0, 1]");
  }
  if (!in(max_curvature, 0, 1) || max_curvature == 0) {
    return InvalidArgument("GeometricGraspnessConfig.max_curvature=", max_curvature,
                           ": must be in (0, 1]");
  }
  if (!in(edge_score, 0, 1)) {
    return InvalidArgument("GeometricGraspnessConfig.edge_score=", edge_score,
                           ": must be in [0, 1]");
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<GeometricGraspnessModel>> GeometricGraspnessModel::Create(
    const GeometricGraspnessConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  return std::unique_ptr<GeometricGraspnessModel>(new GeometricGraspnessModel(config));
}

absl::StatusOr<FloatImage> GeometricGraspnessModel::Predict(const RgbdFrame& frame) const {
  NGF_RETURN_IF_ERROR(frame.Validate());
  NGF_ASSIGN_OR_RETURN(const Cloud c, Backproject(frame));
  std::vector<int> radius_px;
  const std::vector<Vec3f> normals = Normals(c, config_, frame.intrinsics, &radius_px);
  const Eigen::Matrix3f R = frame.T_W_C.R().cast<float>();
  const Vec3f t = frame.T_W_C.t().cast<float>();
  const double height_span = config_.full_height_m - config_.min_height_m;
  FloatImage out(c.width, c.height, 1, 0.0f);
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      const int i = c.Index(u, v);
      if (!c.valid[i]) continue;
      const float z_W = (R * c.points_C[i] + t).z();
      const double h = std::clamp((z_W - config_.min_height_m) / height_span, 0.0, 1.0);
      if (h == 0) continue;
      double shape = config_.edge_score;
      int nb[4];
      if (normals[i] != Vec3f::Zero() &&
          Neighbours(c, u, v, radius_px[i], config_.max_step_m, nb)) {
        Vec3f sum = normals[i];
        bool complete = true;
        for (int k : nb) {
          complete = complete && normals[k] != Vec3f::Zero();
          sum += normals[k];
        }
        if (complete) {
          const double curvature = 1.0 - sum.norm() / 5.0;
          shape = std::clamp(1.0 - curvature / config_.max_curvature, 0.0, 1.0);
        }
      }
      out.at(u, v) = static_cast<float>(h * shape);
    }
  }
  return out;
}

}  // namespace ngf::graspness
