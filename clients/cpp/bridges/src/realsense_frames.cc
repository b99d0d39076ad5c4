#include "ngf/bridges/realsense_frames.h"

#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "ngf/core/status.h"

namespace ngf::bridges {
namespace {

absl::Status CheckRange(const char* field, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    return InvalidArgument("RealSense config: ", field, " must be in [", lo, ", ", hi, "], got ",
                           value);
  }
  return absl::OkStatus();
}

bool AllZero(const std::array<double, 5>& coeffs) {
  for (double c : coeffs) {
    if (c != 0.0) return false;
  }
  return true;
}

bool IsFisheye(RealSenseDistortion model) {
  return model == RealSenseDistortion::kFTheta || model == RealSenseDistortion::kKannalaBrandt4;
}

// Checks the geometry of a pixel view; `what` names the stream in errors.
absl::Status CheckView(const RealSenseImageView& view, int bytes_per_pixel, const char* what) {
  if (view.data == nullptr) return InvalidArgument("RealSense ", what, " frame has no data");
  if (view.bytes_per_pixel != bytes_per_pixel) {
    return InvalidArgument("RealSense ", what, " frame has ", view.bytes_per_pixel,
                           " bytes per pixel, expected ", bytes_per_pixel);
  }
  if (view.width < 1 || view.height < 1 || view.width > CameraIntrinsics::kMaxImageSide ||
      view.height > CameraIntrinsics::kMaxImageSide) {
    return InvalidArgument("RealSense ", what, " frame size ", view.width, "x", view.height,
                           " is not an image size");
  }
  if (view.stride_bytes < view.width * bytes_per_pixel) {
    return InvalidArgument("RealSense ", what, " frame stride ", view.stride_bytes,
                           " bytes is less than width ", view.width, " × ", bytes_per_pixel);
  }
  return absl::OkStatus();
}

const uint8_t* Row(const RealSenseImageView& view, int v) {
  return static_cast<const uint8_t*>(view.data) + static_cast<size_t>(v) * view.stride_bytes;
}

}  // namespace

absl::Status RealSenseConfig::Validate() const {
  const int max_side = CameraIntrinsics::kMaxImageSide;
  NGF_RETURN_IF_ERROR(CheckRange("width", width, 1, max_side));
  NGF_RETURN_IF_ERROR(CheckRange("height", height, 1, max_side));
  if ((depth_width == 0) != (depth_height == 0)) {
    return InvalidArgument("RealSense config: depth_width and depth_height must both be 0 or ",
                           "both set, got ", depth_width, "x", depth_height);
  }
  if (depth_width != 0) {
    NGF_RETURN_IF_ERROR(CheckRange("depth_width", depth_width, 1, max_side));
    NGF_RETURN_IF_ERROR(CheckRange("depth_height", depth_height, 1, max_side));
  }
  NGF_RETURN_IF_ERROR(CheckRange("fps", fps, 1, 300));
  NGF_RETURN_IF_ERROR(CheckRange("warmup_frames", warmup_frames, 0, 1000));
  return CheckRange("timeout_ms", timeout_ms, 1, 600000);
}

const char* RealSenseDistortionName(RealSenseDistortion model) {
  switch (model) {
    case RealSenseDistortion::kNone:
      return "none";
    case RealSenseDistortion::kModifiedBrownConrady:
      return "modified Brown-Conrady";
    case RealSenseDistortion::kInverseBrownConrady:
      return "inverse Brown-Conrady";
    case RealSenseDistortion::kFTheta:
      return "F-Theta";
    case RealSenseDistortion::kBrownConrady:
      return "Brown-Conrady";
    case RealSenseDistortion::kKannalaBrandt4:
      return "Kannala-Brandt4";
    case RealSenseDistortion::kUnknown:
      break;
  }
  return "unknown";
}

RealSenseDistortion RealSenseDistortionFromInt(int rs2_distortion) {
  if (rs2_distortion < 0 || rs2_distortion >= static_cast<int>(RealSenseDistortion::kUnknown)) {
    return RealSenseDistortion::kUnknown;
  }
  return static_cast<RealSenseDistortion>(rs2_distortion);
}

absl::StatusOr<CameraIntrinsics> IntrinsicsFromRealSense(const RealSenseStreamIntrinsics& in,
                                                         std::string* warning) {
  if (warning != nullptr) warning->clear();
  const CameraIntrinsics out{in.width, in.height, in.fx, in.fy, in.ppx, in.ppy};
  NGF_RETURN_IF_ERROR(Annotate(out.Validate(), "RealSense colour stream intrinsics"));
  if (AllZero(in.coeffs)) return out;
  const std::string described = absl::StrCat(RealSenseDistortionName(in.model), " coefficients [",
                                             absl::StrJoin(in.coeffs, ", "), "]");
  if (IsFisheye(in.model) || in.model == RealSenseDistortion::kUnknown) {
    return FailedPrecondition("RealSense colour stream has ", described,
                              "; the pinhole camera model cannot represent this lens");
  }
  if (warning != nullptr) {
    *warning = absl::StrCat("RealSense colour stream has non-zero ", described,
                            "; ignored (the engine uses a pinhole model)");
  }
  return out;
}

absl::StatusOr<DepthImage> DepthFromZ16(const RealSenseImageView& z16, double depth_scale) {
  NGF_RETURN_IF_ERROR(CheckView(z16, 2, "depth (Z16)"));
  if (!std::isfinite(depth_scale) || depth_scale <= 0 || depth_scale > 0.1) {
    return InvalidArgument("RealSense depth scale must be in (0, 0.1] m per unit, got ",
                           depth_scale);
  }
  DepthImage depth(z16.width, z16.height, 1);
  for (int v = 0; v < z16.height; ++v) {
    const uint8_t* src = Row(z16, v);
    float* dst = depth.row(v);
    for (int u = 0; u < z16.width; ++u) {
      uint16_t value;
      std::memcpy(&value, src + 2 * u, sizeof(value));  // rows need not be 2-byte aligned
      dst[u] = value == 0 ? 0.0f : static_cast<float>(value * depth_scale);
    }
  }
  return depth;
}

absl::StatusOr<ColorImage> ColorFromRgb8(const RealSenseImageView& rgb8) {
  NGF_RETURN_IF_ERROR(CheckView(rgb8, 3, "colour (RGB8)"));
  ColorImage color(rgb8.width, rgb8.height, 3);
  for (int v = 0; v < rgb8.height; ++v) {
    std::memcpy(color.row(v), Row(rgb8, v), static_cast<size_t>(rgb8.width) * 3);
  }
  return color;
}

absl::Status CheckAlignedSizes(const RealSenseImageView& aligned_depth,
                               const RealSenseImageView& color,
                               const CameraIntrinsics& intrinsics) {
  if (aligned_depth.width != color.width || aligned_depth.height != color.height) {
    return InvalidArgument("RealSense depth aligned to colour is ", aligned_depth.width, "x",
                           aligned_depth.height, " but the colour frame is ", color.width, "x",
                           color.height, " (rs2::align to colour must give the colour size)");
  }
  if (color.width != intrinsics.width || color.height != intrinsics.height) {
    return InvalidArgument("RealSense colour frame is ", color.width, "x", color.height,
                           " but the colour stream intrinsics are ", intrinsics.width, "x",
                           intrinsics.height);
  }
  return absl::OkStatus();
}

absl::StatusOr<CapturedFrame> AssembleRealSenseFrame(const RealSenseImageView& aligned_depth,
                                                     const RealSenseImageView& color,
                                                     double depth_scale,
                                                     const CameraIntrinsics& intrinsics,
                                                     double timestamp_ms, const SE3& T_W_C) {
  NGF_RETURN_IF_ERROR(CheckAlignedSizes(aligned_depth, color, intrinsics));
  CapturedFrame out;
  NGF_ASSIGN_OR_RETURN(out.frame.depth_m, DepthFromZ16(aligned_depth, depth_scale));
  NGF_ASSIGN_OR_RETURN(out.frame.rgb, ColorFromRgb8(color));
  out.frame.intrinsics = intrinsics;
  out.frame.T_W_C = T_W_C;
  out.has_pose = false;
  out.timestamp_s = std::isfinite(timestamp_ms) && timestamp_ms > 0 ? timestamp_ms * 1e-3 : 0.0;
  return out;
}

}  // namespace ngf::bridges
