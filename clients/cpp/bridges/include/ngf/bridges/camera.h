// The camera interface of the active-grasp loop: one registered RGB-D frame per Capture.
//
// A camera knows its intrinsics and returns depth in metres (0 = invalid) with colour
// registered to it (same size, same intrinsics). It does not know where it is: the loop
// supplies the camera pose T_W_C (robot TCP pose × hand-eye transform), except for replayed
// recordings, which carry their own pose (CapturedFrame::has_pose).
//
// Thread safety: a Camera is used by one thread at a time.
#ifndef NGF_BRIDGES_CAMERA_H_
#define NGF_BRIDGES_CAMERA_H_

#include <string>

#include "absl/status/statusor.h"
#include "ngf/core/rgbd_frame.h"

namespace ngf::bridges {

struct CapturedFrame {
  // intrinsics, depth_m (metres, 0 = invalid) and rgb are filled. T_W_C is the recording's own
  // pose when has_pose (replay), otherwise a copy of the pose passed to Capture. label is filled
  // by simulated cameras and by recordings that have labels, empty otherwise.
  RgbdFrame frame;
  bool has_pose = false;
  double timestamp_s = 0;  // the device's clock (seconds); 0 when unknown
};

class Camera {
 public:
  virtual ~Camera() = default;
  // "sim", "replay", "realsense".
  virtual std::string kind() const = 0;
  // Captures one frame. `T_W_C` is where the loop believes the camera is (simulated cameras
  // render from it; real ones ignore it).
  virtual absl::StatusOr<CapturedFrame> Capture(const SE3& T_W_C) = 0;
};

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_CAMERA_H_
