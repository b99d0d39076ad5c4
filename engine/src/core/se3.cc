#include "ngf/core/se3.h"

#include <cmath>

#include "absl/strings/str_format.h"
#include "ngf/core/status.h"

namespace ngf {

SE3 SE3::RotZ(double yaw_rad) {
  return SE3(Eigen::AngleAxisd(yaw_rad, Vec3d::UnitZ()).toRotationMatrix(), Vec3d::Zero());
}

absl::StatusOr<SE3> SE3::FromMatrix(const Mat4d& m, double tol) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(m(r, c))) {
        return InvalidArgument("pose entry (", r, ",", c, ") is not finite: ", m(r, c));
      }
    }
  }
  const double expect[4] = {0, 0, 0, 1};
  for (int c = 0; c < 4; ++c) {
    if (std::abs(m(3, c) - expect[c]) > tol) {
      return InvalidArgument("pose last row entry (3,", c, ") is ", m(3, c), ", expected ",
                             expect[c]);
    }
  }
  const Mat3d R = m.block<3, 3>(0, 0);
  const double ortho_err = (R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho_err > tol * 10) {
    return InvalidArgument("pose rotation is not orthonormal: max |R^T R - I| = ", ortho_err);
  }
  const double det = R.determinant();
  if (std::abs(det - 1.0) > tol * 10) {
    return InvalidArgument("pose rotation determinant is ", det, ", expected +1");
  }
  return SE3(R, m.block<3, 1>(0, 3));
}

Mat4d SE3::matrix() const {
  Mat4d m = Mat4d::Identity();
  m.block<3, 3>(0, 0) = R_;
  m.block<3, 1>(0, 3) = t_;
  return m;
}

std::string SE3::DebugString() const {
  const Quatd q = quaternion();
  return absl::StrFormat("SE3(t=[%.4f %.4f %.4f] q_wxyz=[%.4f %.4f %.4f %.4f])", t_.x(), t_.y(),
                         t_.z(), q.w(), q.x(), q.y(), q.z());
}

Mat3d LookRotation(const Vec3d& forward, const Vec3d& right_hint) {
  const Vec3d z = forward.normalized();
  Vec3d x = right_hint - right_hint.dot(z) * z;
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Vec3d y = z.cross(x);
  Mat3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

SE3 LookAt(const Vec3d& eye, const Vec3d& target, const Vec3d& up) {
  const Vec3d z = (target - eye).normalized();
  // Camera y points down in the image, so x = y × z with y ≈ −up, i.e. x = z × up.
  Vec3d x = z.cross(up);
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  return SE3(LookRotation(z, x), eye);
}

}  // namespace ngf
