#include "ngf/core/rgbd_frame.h"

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

}  // namespace ngf
