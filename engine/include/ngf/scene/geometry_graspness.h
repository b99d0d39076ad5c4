// The comparison sampler of paper Fig. 5 (issue 12): graspness "predicted from explicit
// geometry" instead of decoded from the field. The reconstructed mesh is rendered at each
// observed view (depth by ray casting), the graspness model runs on that depth, and every mesh
// vertex takes the mean prediction over the pixels whose hit triangle it belongs to, over all
// views. Seeds sampled from it (grasp::SampleGraspSeeds) are what the neural graspness sampling
// is compared with.
#ifndef NGF_SCENE_GEOMETRY_GRASPNESS_H_
#define NGF_SCENE_GEOMETRY_GRASPNESS_H_

#include <memory>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/graspness/graspness_model.h"

namespace ngf::scene {

// `mesh_W` with its "graspness" scalar replaced by the geometry-predicted one (0 where no view
// saw the vertex). `intrinsics` is the camera of the renders (e.g. the mapping resolution).
// InvalidArgument for an empty mesh, no views or invalid intrinsics; the model's errors.
absl::StatusOr<std::shared_ptr<const TriangleMesh>> GeometryPredictedGraspnessMesh(
    std::shared_ptr<const TriangleMesh> mesh_W, const graspness::GraspnessModel& model,
    const CameraIntrinsics& intrinsics, absl::Span<const SE3> views_T_W_C);

}  // namespace ngf::scene

#endif  // NGF_SCENE_GEOMETRY_GRASPNESS_H_
