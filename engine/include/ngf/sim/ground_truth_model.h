// The simulator's ground truth as a GraspnessModel: per-pixel graspness of a
// frame (min–max normalised per frame, as GSNet's labels) from the scene's
// grasp labels. Used as the graspness "network" until the learned model ships,
// and as an oracle in benchmarks.
#ifndef NGF_SIM_GROUND_TRUTH_MODEL_H_
#define NGF_SIM_GROUND_TRUTH_MODEL_H_

#include <memory>
#include <string>

#include "ngf/graspness/graspness_model.h"
#include "ngf/sim/ground_truth.h"

namespace ngf::sim {

class GroundTruthGraspnessModel : public graspness::GraspnessModel {
 public:
  explicit GroundTruthGraspnessModel(std::shared_ptr<const SceneGroundTruth> gt,
                                     bool normalized = true)
      : gt_(std::move(gt)), normalized_(normalized) {}
  absl::StatusOr<FloatImage> Predict(const RgbdFrame& frame) const override;
  std::string name() const override { return "sim-ground-truth"; }

 private:
  std::shared_ptr<const SceneGroundTruth> gt_;
  bool normalized_;
};

}  // namespace ngf::sim

#endif  // NGF_SIM_GROUND_TRUTH_MODEL_H_
