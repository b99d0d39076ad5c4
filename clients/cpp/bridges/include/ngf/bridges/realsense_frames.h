// The device-independent half of the RealSense camera bridge (realsense_camera.h): its
// configuration and the conversion of librealsense2 frames and intrinsics into engine types.
// Nothing here includes librealsense2, so it is always built and unit-tested; the bridge copies
// the fields it reads from rs2 objects into the plain views below.
//
// Units and conventions:
//  - Z16 depth: uint16 per pixel, metres = value × depth_scale (rs2::depth_sensor::
//    get_depth_scale, typically 0.001 on D400 cameras); 0 = no measurement and stays 0.
//  - RGB8 colour: 3 bytes per pixel, R first, rows `stride_bytes` apart (≥ 3·width).
//  - Intrinsics: rs2_intrinsics (fx, fy, ppx, ppy in pixels, integer pixel coordinates at
//    pixel centres, as CameraIntrinsics) of the colour stream, to which depth is aligned.
//  - Distortion: the engine's camera is a pinhole (ngf/core/intrinsics.h). The distortion
//    coefficients are ignored: all zero (the D400 colour stream's usual calibration) is exact;
//    non-zero Brown–Conrady-family coefficients (modified, inverse, plain) are ignored with a
//    warning (pixels far from the centre are then off by the lens's residual distortion);
//    non-zero fish-eye coefficients (F-Theta, Kannala–Brandt) are an error, a pinhole cannot
//    stand in for those lenses.
//
// Thread safety: the functions are pure; call them from any thread.
#ifndef NGF_BRIDGES_REALSENSE_FRAMES_H_
#define NGF_BRIDGES_REALSENSE_FRAMES_H_

#include <array>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/bridges/camera.h"
#include "ngf/core/intrinsics.h"

namespace ngf::bridges {

struct RealSenseConfig {
  int width = 1280;  // colour stream (and, after alignment, depth) size in pixels
  int height = 720;
  int depth_width = 0;  // depth stream size before alignment; 0 = the colour size
  int depth_height = 0;
  int fps = 30;            // of both streams
  int warmup_frames = 30;  // framesets discarded after start (auto-exposure settles)
  int timeout_ms = 5000;   // per wait_for_frames; DeadlineExceeded after it
  // OK when sizes are in [1, CameraIntrinsics::kMaxImageSide] (depth sizes may be 0, both or
  // neither), fps in [1, 300], warmup_frames in [0, 1000], timeout_ms in [1, 600000]. The error
  // names the field and the value.
  absl::Status Validate() const;
};

// rs2_distortion, mirrored (same order as librealsense2's enum).
enum class RealSenseDistortion {
  kNone,
  kModifiedBrownConrady,
  kInverseBrownConrady,
  kFTheta,
  kBrownConrady,
  kKannalaBrandt4,
  kUnknown,
};
const char* RealSenseDistortionName(RealSenseDistortion model);
// rs2_distortion's integer value → the mirror (kUnknown outside the known range).
RealSenseDistortion RealSenseDistortionFromInt(int rs2_distortion);

// The fields of an rs2_intrinsics.
struct RealSenseStreamIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, ppx = 0, ppy = 0;
  RealSenseDistortion model = RealSenseDistortion::kNone;
  std::array<double, 5> coeffs{};  // Brown–Conrady order: k1, k2, p1, p2, k3
};

// Pinhole intrinsics of `in` (see the distortion rule above). `warning` (may be null) receives
// the message for ignored non-zero coefficients, "" otherwise; the caller decides where it goes.
// Errors: the CameraIntrinsics::Validate error of the values; FailedPrecondition for fish-eye
// coefficients.
absl::StatusOr<CameraIntrinsics> IntrinsicsFromRealSense(const RealSenseStreamIntrinsics& in,
                                                         std::string* warning);

// A borrowed view of one video frame's pixels (rs2::video_frame::get_data etc.). Not owned.
struct RealSenseImageView {
  const void* data = nullptr;
  int width = 0, height = 0;
  int stride_bytes = 0;     // row pitch
  int bytes_per_pixel = 0;  // 2 for Z16, 3 for RGB8
};

// Z16 → metres (float), value × depth_scale; 0 stays 0. depth_scale must be finite and in
// (0, 0.1] m per unit. Errors name the bad field (null data, bytes per pixel, stride, size).
absl::StatusOr<DepthImage> DepthFromZ16(const RealSenseImageView& z16, double depth_scale);
// RGB8 → ColorImage. Errors as DepthFromZ16.
absl::StatusOr<ColorImage> ColorFromRgb8(const RealSenseImageView& rgb8);

// OK when the depth aligned to colour has the colour frame's size and both have the
// intrinsics' size; InvalidArgument naming the sizes otherwise.
absl::Status CheckAlignedSizes(const RealSenseImageView& aligned_depth,
                               const RealSenseImageView& color, const CameraIntrinsics& intrinsics);

// One captured frame from an aligned frameset: the size check, DepthFromZ16, ColorFromRgb8;
// frame.T_W_C = `T_W_C` (not measured: has_pose = false); timestamp from milliseconds.
absl::StatusOr<CapturedFrame> AssembleRealSenseFrame(const RealSenseImageView& aligned_depth,
                                                     const RealSenseImageView& color,
                                                     double depth_scale,
                                                     const CameraIntrinsics& intrinsics,
                                                     double timestamp_ms, const SE3& T_W_C);

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_REALSENSE_FRAMES_H_
