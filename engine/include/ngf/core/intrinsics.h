// Pinhole camera intrinsics (OpenCV convention, no distortion).
//
// Pixel (u, v) = (column, row); the centre of pixel (i, j) is at u = i, v = j
// (integer coordinates are pixel centres, as OpenCV and GraspNet's
// back-projection use). A camera-frame point p (z forward, metres) projects to
// u = fx·x/z + cx, v = fy·y/z + cy.
#ifndef NGF_CORE_INTRINSICS_H_
#define NGF_CORE_INTRINSICS_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/core/types.h"

namespace ngf {

struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;

  // The RealSense D435 colour-aligned intrinsics GraspNet-1Billion uses (1280×720).
  static CameraIntrinsics RealSenseD435();

  // OK when the values are those of a camera: width and height in
  // [1, kMaxImageSide], fx and fy in [kMinFocalPx, kMaxFocalPx], the principal
  // point within half an image of the image (cx in [-width/2, 3·width/2], cy
  // likewise). The error names the field and the value.
  absl::Status Validate() const;
  static constexpr int kMaxImageSide = 16384;
  static constexpr double kMinFocalPx = 0.01;
  static constexpr double kMaxFocalPx = 1e6;

  // Intrinsics of the same camera imaged at 1/`factor` of the resolution, with
  // pixel centres preserved: a downsampled pixel covers `factor`×`factor`
  // original pixels and its centre is their centre. `factor` ≥ 1; width and
  // height are divided and rounded down.
  absl::StatusOr<CameraIntrinsics> Downsampled(int factor) const;

  // Camera-frame point → pixel coordinates. Returns false when z ≤ 0.
  bool Project(const Vec3d& p_C, Vec2d* uv) const;
  // Pixel (u, v) and z-depth (metres along the optical axis) → camera-frame point.
  Vec3d Backproject(double u, double v, double depth_m) const {
    return Vec3d((u - cx) * depth_m / fx, (v - cy) * depth_m / fy, depth_m);
  }
  // Ray direction through (u, v) with unit z component (so ray t equals z-depth).
  Vec3d RayDirection(double u, double v) const { return Vec3d((u - cx) / fx, (v - cy) / fy, 1.0); }
  bool InImage(double u, double v) const {
    return u > -0.5 && v > -0.5 && u < width - 0.5 && v < height - 0.5;
  }
  Mat3d K() const;
  static absl::StatusOr<CameraIntrinsics> FromK(const Mat3d& K, int width, int height);
  std::string DebugString() const;
  friend bool operator==(const CameraIntrinsics&, const CameraIntrinsics&) = default;
};

}  // namespace ngf

#endif  // NGF_CORE_INTRINSICS_H_
