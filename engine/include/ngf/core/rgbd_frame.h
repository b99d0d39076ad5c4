// One RGB-D observation: what a camera (real or simulated) hands the engine.
#ifndef NGF_CORE_RGBD_FRAME_H_
#define NGF_CORE_RGBD_FRAME_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/core/image.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"

namespace ngf {

struct RgbdFrame {
  CameraIntrinsics intrinsics;  // of depth and colour (registered to each other)
  SE3 T_W_C;                    // camera pose in the world (table) frame
  DepthImage depth_m;           // z-depth in metres, 0 = invalid
  ColorImage rgb;               // may be empty when the source has no colour
  LabelImage label;             // simulation / dataset only; may be empty

  // OK when intrinsics are valid, depth matches their size, colour and labels
  // are empty or match, and the pose is rigid. Errors name the field.
  absl::Status Validate() const;
};

// `frame` at 1/factor of its resolution: coarse pixel (u, v) is original pixel
// (factor·u + factor/2, factor·v + factor/2), the one nearest its factor × factor block's centre
// (no averaging: depth edges stay sharp, labels stay labels), and the intrinsics are those of
// Downsampled(factor) with the principal point placed so that each coarse pixel keeps its
// original pixel's ray exactly (for odd factors that is Downsampled(factor) itself; for even
// ones half an original pixel from it). factor 1 returns a copy. The errors of Validate and of
// Downsampled.
absl::StatusOr<RgbdFrame> DecimateFrame(const RgbdFrame& frame, int factor);

// A per-pixel map computed at 1/factor of `frame`'s resolution (e.g. on DecimateFrame's output)
// brought back to the frame's size: pixel (u, v) takes coarse pixel (u / factor, v / factor),
// clamped to the coarse image; 0 where the frame has no depth. `coarse` must be non-empty.
FloatImage ExpandToFrame(const FloatImage& coarse, int factor, const RgbdFrame& frame);

}  // namespace ngf

#endif  // NGF_CORE_RGBD_FRAME_H_
