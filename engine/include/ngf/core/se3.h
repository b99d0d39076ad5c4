// Rigid transforms. A pose named T_A_B maps coordinates in frame B into frame A:
//   p_A = T_A_B * p_B,   T_A_C = T_A_B * T_B_C.
// Rotations are kept orthonormal by construction; FromMatrix() validates input.
#ifndef NGF_CORE_SE3_H_
#define NGF_CORE_SE3_H_

#include <string>

#include "absl/status/statusor.h"
#include "ngf/core/types.h"

namespace ngf {

class SE3 {
 public:
  SE3() : R_(Mat3d::Identity()), t_(Vec3d::Zero()) {}
  // `R` must be a rotation matrix (not checked here; see FromMatrix for checked input).
  SE3(const Mat3d& R, const Vec3d& t) : R_(R), t_(t) {}
  SE3(const Quatd& q, const Vec3d& t) : R_(q.normalized().toRotationMatrix()), t_(t) {}

  static SE3 Identity() { return SE3(); }
  static SE3 Translation(const Vec3d& t) { return SE3(Mat3d::Identity(), t); }
  static SE3 RotZ(double yaw_rad);
  // Checks that `m` is rigid: last row (0,0,0,1), R orthonormal with det +1 within `tol`,
  // all entries finite. The error names the first offending entry or property.
  static absl::StatusOr<SE3> FromMatrix(const Mat4d& m, double tol = 1e-6);

  const Mat3d& R() const { return R_; }
  const Vec3d& t() const { return t_; }
  Mat3d& R() { return R_; }
  Vec3d& t() { return t_; }
  Quatd quaternion() const { return Quatd(R_); }

  Mat4d matrix() const;
  SE3 inverse() const { return SE3(R_.transpose(), -(R_.transpose() * t_)); }
  Vec3d operator*(const Vec3d& p) const { return R_ * p + t_; }
  SE3 operator*(const SE3& o) const { return SE3(R_ * o.R_, R_ * o.t_ + t_); }
  Vec3d Rotate(const Vec3d& v) const { return R_ * v; }

  // Largest absolute entry difference of the 4x4 matrices.
  double MaxAbsDiff(const SE3& o) const { return (matrix() - o.matrix()).cwiseAbs().maxCoeff(); }
  std::string DebugString() const;

 private:
  Mat3d R_;
  Vec3d t_;
};

// Rotation whose z axis is `forward` and whose x axis is as close as possible to
// `right_hint` (a camera looking along `forward` with image x ≈ right_hint).
Mat3d LookRotation(const Vec3d& forward, const Vec3d& right_hint);

// Pose of an OpenCV camera (x right, y down, z forward) at `eye` looking at
// `target`, with image "up" (−y) as close as possible to `up` (world frame).
SE3 LookAt(const Vec3d& eye, const Vec3d& target, const Vec3d& up = Vec3d::UnitZ());

}  // namespace ngf

#endif  // NGF_CORE_SE3_H_
