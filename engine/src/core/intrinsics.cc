#include "ngf/core/intrinsics.h"

#include <cmath>
#include <tuple>
#include <utility>

#include "absl/strings/str_format.h"
#include "ngf/core/status.h"

namespace ngf {

CameraIntrinsics CameraIntrinsics::RealSenseD435() {
  return CameraIntrinsics{1280, 720, 927.17, 927.37, 651.32, 349.62};
}

absl::Status CameraIntrinsics::Validate() const {
  if (width < 1 || width > kMaxImageSide) {
    return InvalidArgument("intrinsics width must be in [1, ", kMaxImageSide, "], got ", width);
  }
  if (height < 1 || height > kMaxImageSide) {
    return InvalidArgument("intrinsics height must be in [1, ", kMaxImageSide, "], got ", height);
  }
  for (const auto& [name, f] : {std::pair{"fx", fx}, std::pair{"fy", fy}}) {
    if (!(f >= kMinFocalPx && f <= kMaxFocalPx)) {
      return InvalidArgument("intrinsics ", name, " must be in [", kMinFocalPx, ", ", kMaxFocalPx,
                             "] px, got ", f);
    }
  }
  for (const auto& [name, c, side] : {std::tuple{"cx", cx, width}, std::tuple{"cy", cy, height}}) {
    if (!(c >= -0.5 * side && c <= 1.5 * side)) {
      return InvalidArgument("intrinsics ", name, " must be in [", -0.5 * side, ", ", 1.5 * side,
                             "] px (image side ", side, " px), got ", c);
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<CameraIntrinsics> CameraIntrinsics::Downsampled(int factor) const {
  if (factor < 1) return InvalidArgument("downsampling factor must be >= 1, got ", factor);
  if (width / factor < 1 || height / factor < 1) {
    return InvalidArgument("downsampling factor ", factor, " too large for ", width, "x", height);
  }
  const double s = 1.0 / factor;
  // Original pixel centre u maps to (u + 0.5)·s − 0.5 in the coarse grid.
  return CameraIntrinsics{width / factor, height / factor,      fx * s,
                          fy * s,         (cx + 0.5) * s - 0.5, (cy + 0.5) * s - 0.5};
}

bool CameraIntrinsics::Project(const Vec3d& p_C, Vec2d* uv) const {
  if (!(p_C.z() > 0)) return false;
  *uv = Vec2d(fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy);
  return true;
}

Mat3d CameraIntrinsics::K() const {
  Mat3d K = Mat3d::Identity();
  K(0, 0) = fx;
  K(1, 1) = fy;
  K(0, 2) = cx;
  K(1, 2) = cy;
  return K;
}

absl::StatusOr<CameraIntrinsics> CameraIntrinsics::FromK(const Mat3d& K, int width, int height) {
  if (K(0, 1) != 0 || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    return InvalidArgument("camera matrix K must be [[fx,0,cx],[0,fy,cy],[0,0,1]]; got K(0,1)=",
                           K(0, 1), " K(2,2)=", K(2, 2));
  }
  CameraIntrinsics in{width, height, K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
  absl::Status s = in.Validate();
  if (!s.ok()) return s;
  return in;
}

std::string CameraIntrinsics::DebugString() const {
  return absl::StrFormat("%dx%d fx=%.3f fy=%.3f cx=%.3f cy=%.3f", width, height, fx, fy, cx, cy);
}

}  // namespace ngf
