// The input contract of the learned view-graspness network (DESIGN §5, issue 12): the channels
// computed from one frame's depth and camera pose, the same for the training data (`ngf dataset`)
// and for inference, so that a model sees at run time what it was trained on.
//
// Channel-first float32, kGraspnessInputChannels × height × width, at the frame's resolution:
//   0  depth_m      z-depth in metres, 0 where the sensor has none
//   1  height_m     height of the point above the table (z in W), 0 where no depth
//   2–4 normal_C    unit surface normal in the camera frame, facing the camera, from neighbours
//                   8 mm away (graspness/depth_geometry.h); 0 where no depth or the support
//                   crosses a depth discontinuity of more than 1 cm
#ifndef NGF_GRASPNESS_MODEL_INPUT_H_
#define NGF_GRASPNESS_MODEL_INPUT_H_

#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/rgbd_frame.h"

namespace ngf::graspness {

inline constexpr int kGraspnessInputChannels = 5;

// The channels of `frame` (C × H × W, row-major planes). The errors of RgbdFrame::Validate, and
// InvalidArgument naming the pixel for a negative or non-finite depth.
absl::StatusOr<std::vector<float>> PrepareGraspnessInput(const RgbdFrame& frame);

}  // namespace ngf::graspness

#endif  // NGF_GRASPNESS_MODEL_INPUT_H_
