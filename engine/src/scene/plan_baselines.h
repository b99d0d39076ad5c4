// What the baseline next-best-view policies build once per PlanNext from the scene's state
// (internal to scene; the policies are documented at PlanPolicy in scene.h).
#ifndef NGF_SRC_SCENE_PLAN_BASELINES_H_
#define NGF_SRC_SCENE_PLAN_BASELINES_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/grasp/grasp_detector.h"
#include "ngf/grasp/grasp_seeds.h"
#include "ngf/mapping/mapper.h"
#include "ngf/planning/rear_side_gain.h"

namespace ngf::scene::internal {

// close_loop: the field's TSDF on a voxel grid over the field's box, each voxel observed when
// a keyframe sees its centre no more than one truncation behind the measured surface
// (mapping::ObservationCounter), encoded as planning::VoxelTsdf describes.
absl::StatusOr<planning::VoxelTsdf> BuildObservedTsdf(const mapping::Mapper& mapper, float voxel_m);

// ActiveNeRF's prior variance of a point: β_min + 1/(1 + n) with n the keyframes that
// observed it (the closest faithful variant of its learned uncertainty head: high where no view
// constrained the field, shrinking with every view that did).
inline constexpr float kActiveNerfBetaMin = 0.01f;

// affordance (ACE-NBV-like surrogate): the grasp quality the detector finds on the current mesh
// with the approach fixed to a candidate's optical axis, at up to `max_points` graspness seeds.
class AffordanceScorer {
 public:
  static absl::StatusOr<AffordanceScorer> Create(std::shared_ptr<const TriangleMesh> mesh,
                                                 std::shared_ptr<const geometry::RayScene> rays,
                                                 float seed_threshold, int max_points);
  // The best grasp score over the points with approach = the camera's z axis in W (0 when none
  // passes).
  double Score(const SE3& T_W_C) const;

 private:
  std::vector<grasp::GraspSeed> points_;
  std::shared_ptr<const grasp::GraspDetector> detector_;
};

}  // namespace ngf::scene::internal

#endif  // NGF_SRC_SCENE_PLAN_BASELINES_H_
