// The view-graspness model interface (DESIGN §5): per-pixel graspness in
// [0, 1] predicted from one RGB-D frame. The mapper trains the field's
// graspness planes against these targets (phase B).
//
// Implementations: the simulator's ground truth (sim/ground_truth_model.h,
// for benchmarks and tests), and later the shipped ONNX network and a
// geometric fallback. Predict() must be safe to call from several threads on
// different frames.
#ifndef NGF_GRASPNESS_GRASPNESS_MODEL_H_
#define NGF_GRASPNESS_GRASPNESS_MODEL_H_

#include <string>

#include "absl/status/statusor.h"
#include "ngf/core/image.h"
#include "ngf/core/rgbd_frame.h"

namespace ngf::graspness {

class GraspnessModel {
 public:
  virtual ~GraspnessModel() = default;
  // Graspness at every pixel of `frame` (same size as its depth), 0 where the
  // frame has no depth. Errors name what was wrong with the input.
  virtual absl::StatusOr<FloatImage> Predict(const RgbdFrame& frame) const = 0;
  virtual std::string name() const = 0;
};

}  // namespace ngf::graspness

#endif  // NGF_GRASPNESS_GRASPNESS_MODEL_H_
