// A graspness model without weights (DESIGN §5): per-pixel graspness from the geometry of one
// depth image. It is the fallback when no network is available, and the baseline the learned
// model must beat (issue 12's MAE / AUROC comparison).
//
// For each pixel with depth, the point in the table frame W (z up, table at z = 0) gives
//   height term  h = clamp((z_W − min_height_m) / (full_height_m − min_height_m), 0, 1)
//                (the table, and points so low that the gripper would hit it, score 0), and
//   shape term   s = clamp(1 − (1 − |mean normal|) / max_curvature, 0, 1)
//                over the pixel's neighbours one support radius away (a flat or gently curved
//                patch scores 1; a crease, a corner or a tiny thin part scores less), or
//                `edge_score` where the support crosses a depth discontinuity (an object's
//                silhouette: graspable from the side, less surely).
// graspness = h · s, in [0, 1]; 0 where the depth is 0. The support radius is metric
// (support_radius_m at the pixel's depth, 1–8 px), so the output does not depend on the image
// resolution beyond sampling. Thread-safe: Predict is const and keeps no state.
#ifndef NGF_GRASPNESS_GEOMETRIC_MODEL_H_
#define NGF_GRASPNESS_GEOMETRIC_MODEL_H_

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/graspness/graspness_model.h"

namespace ngf::graspness {

struct GeometricGraspnessConfig {
  double min_height_m = 0.005;      // at or below: table (graspness 0)
  double full_height_m = 0.02;      // from here on the table no longer limits the gripper
  double support_radius_m = 0.008;  // neighbourhood of the normal and curvature estimate
  double max_step_m = 0.01;         // a larger depth jump to a neighbour is a discontinuity
  double max_curvature = 0.25;      // 1 − |mean normal| at which the shape term reaches 0
  double edge_score = 0.5;          // shape term across a discontinuity, in [0, 1]

  // InvalidArgument naming the field when a value is not finite or out of its range
  // (0 ≤ min_height_m < full_height_m ≤ 1, 0 < support_radius_m ≤ 0.1, 0 < max_step_m ≤ 1,
  // 0 < max_curvature ≤ 1, 0 ≤ edge_score ≤ 1).
  absl::Status Validate() const;
};

class GeometricGraspnessModel : public GraspnessModel {
 public:
  // InvalidArgument for an invalid config.
  static absl::StatusOr<std::unique_ptr<GeometricGraspnessModel>> Create(
      const GeometricGraspnessConfig& config = {});

  // Graspness of every pixel of `frame.depth_m`; the errors of RgbdFrame::Validate and
  // InvalidArgument for negative or non-finite depth (naming the pixel).
  absl::StatusOr<FloatImage> Predict(const RgbdFrame& frame) const override;
  std::string name() const override { return "geometric"; }
  const GeometricGraspnessConfig& config() const { return config_; }

 private:
  explicit GeometricGraspnessModel(const GeometricGraspnessConfig& config) : config_(config) {}
  GeometricGraspnessConfig config_;
};

}  // namespace ngf::graspness

#endif  // NGF_GRASPNESS_GEOMETRIC_MODEL_H_
