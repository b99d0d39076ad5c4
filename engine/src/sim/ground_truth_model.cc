#include "ngf/sim/ground_truth_model.h"

#include "ngf/core/status.h"

namespace ngf::sim {

absl::StatusOr<FloatImage> GroundTruthGraspnessModel::Predict(const RgbdFrame& frame) const {
  NGF_ASSIGN_OR_RETURN(PixelGraspness px, gt_->RenderPixelGraspness(frame));
  return normalized_ ? std::move(px.normalized) : std::move(px.raw);
}

}  // namespace ngf::sim
