#include "ngf/graspness/geometric_model.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "graspness/depth_geometry.h"
#include "ngf/core/status.h"

namespace ngf::graspness {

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
  NGF_ASSIGN_OR_RETURN(const internal::DepthCloud c, internal::BackprojectDepth(frame));
  const internal::NormalOptions normal_options{config_.support_radius_m, config_.max_step_m};
  std::vector<int> radius_px;
  const std::vector<Vec3f> normals =
      internal::DepthNormals(c, normal_options, frame.intrinsics, &radius_px);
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
      if (normals[i] != Vec3f::Zero()) {
        // A normal exists only where DepthNormals found all four support neighbours.
        const int r = radius_px[i];
        const int nb[4] = {i - r, i + r, i - r * c.width, i + r * c.width};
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
