#include "ngf/bridges/robot.h"

#include <algorithm>
#include <cmath>

#include "ngf/core/status.h"

namespace ngf::bridges {
namespace {

absl::Status CheckPositive(const char* name, double value) {
  if (!std::isfinite(value) || value <= 0) {
    return InvalidArgument("options.", name, " is ", value, ", must be finite and > 0");
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateMoveRequest(const SE3& T_B_E, const MoveOptions& options) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(T_B_E.t()[i])) {
      return InvalidArgument("T_B_E.t[", i, "] is not finite: ", T_B_E.t()[i]);
    }
    for (int j = 0; j < 3; ++j) {
      if (!std::isfinite(T_B_E.R()(i, j))) {
        return InvalidArgument("T_B_E.R(", i, ",", j, ") is not finite: ", T_B_E.R()(i, j));
      }
    }
  }
  const Mat3d& R = T_B_E.R();
  const double ortho_err = (R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho_err > 1e-6) {
    return InvalidArgument("T_B_E.R is not orthonormal: max |R^T R - I| = ", ortho_err);
  }
  if (std::abs(R.determinant() - 1.0) > 1e-6) {
    return InvalidArgument("T_B_E.R has determinant ", R.determinant(), ", expected +1");
  }
  NGF_RETURN_IF_ERROR(CheckPositive("speed_m_per_s", options.speed_m_per_s));
  NGF_RETURN_IF_ERROR(CheckPositive("acceleration_m_per_s2", options.acceleration_m_per_s2));
  NGF_RETURN_IF_ERROR(CheckPositive("position_tolerance_m", options.position_tolerance_m));
  NGF_RETURN_IF_ERROR(CheckPositive("rotation_tolerance_rad", options.rotation_tolerance_rad));
  return CheckPositive("timeout_s", options.timeout_s);
}

double RotationAngleBetween(const Mat3d& R_a, const Mat3d& R_b) {
  // Through the quaternion: acos of the trace loses precision near 0 and π.
  Quatd q(R_a.transpose() * R_b);
  q.normalize();
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

}  // namespace ngf::bridges
