#include "ngf/core/rgbd_frame.h"

#include <algorithm>

#include "ngf/core/status.h"

namespace ngf {

absl::Status RgbdFrame::Validate() const {
  NGF_RETURN_IF_ERROR(intrinsics.Validate());
  if (depth_m.width() != intrinsics.width || depth_m.height() != intrinsics.height ||
      depth_m.channels() != 1) {
    return InvalidArgument("frame depth is ", depth_m.width(), "x", depth_m.height(), "x",
                           depth_m.channels(), ", intrinsics expect ", intrinsics.width, "x",
                           intrinsics.height, "x1");
  }
  if (!rgb.empty() && (rgb.width() != intrinsics.width || rgb.height() != intrinsics.height ||
                       rgb.channels() != 3)) {
    return InvalidArgument("frame colour is ", rgb.width(), "x", rgb.height(), "x", rgb.channels(),
                           ", intrinsics expect ", intrinsics.width, "x", intrinsics.height, "x3");
  }
  if (!label.empty() &&
      (label.width() != intrinsics.width || label.height() != intrinsics.height)) {
    return InvalidArgument("frame label image is ", label.width(), "x", label.height(),
                           ", intrinsics expect ", intrinsics.width, "x", intrinsics.height);
  }
  auto pose = SE3::FromMatrix(T_W_C.matrix());
  if (!pose.ok()) return Annotate(pose.status(), "frame T_W_C");
  return absl::OkStatus();
}

namespace {

template <typename T>
Image<T> DecimateImage(const Image<T>& in, int f, int width, int height) {
  if (in.empty()) return Image<T>();
  Image<T> out(width, height, in.channels(), T{});
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      for (int c = 0; c < in.channels(); ++c) {
        out.at(u, v, c) = in.at(f * u + f / 2, f * v + f / 2, c);
      }
    }
  }
  return out;
}

}  // namespace

absl::StatusOr<RgbdFrame> DecimateFrame(const RgbdFrame& frame, int factor) {
  NGF_RETURN_IF_ERROR(frame.Validate());
  RgbdFrame d;
  NGF_ASSIGN_OR_RETURN(d.intrinsics, frame.intrinsics.Downsampled(factor));
  // Coarse pixel u samples original pixel factor·u + factor/2: its ray, exactly.
  const int k = factor / 2;
  d.intrinsics.cx = (frame.intrinsics.cx - k) / factor;
  d.intrinsics.cy = (frame.intrinsics.cy - k) / factor;
  d.T_W_C = frame.T_W_C;
  const int w = d.intrinsics.width, h = d.intrinsics.height;
  d.depth_m = DecimateImage(frame.depth_m, factor, w, h);
  d.rgb = DecimateImage(frame.rgb, factor, w, h);
  d.label = DecimateImage(frame.label, factor, w, h);
  return d;
}

FloatImage ExpandToFrame(const FloatImage& coarse, int factor, const RgbdFrame& frame) {
  const int w = frame.depth_m.width(), h = frame.depth_m.height();
  FloatImage out(w, h, 1, 0.0f);
  for (int v = 0; v < h; ++v) {
    const int sv = std::min(v / factor, coarse.height() - 1);
    for (int u = 0; u < w; ++u) {
      if (frame.depth_m.at(u, v) > 0) {
        out.at(u, v) = coarse.at(std::min(u / factor, coarse.width() - 1), sv);
      }
    }
  }
  return out;
}

}  // namespace ngf
