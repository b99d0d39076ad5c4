// The detector's ceiling input (issue 12): the simulated scene's true mesh with ground-truth
// graspness on every vertex, as Scene::mesh() carries the field's (vertex scalar "graspness").
// Grasp detection on it (grasp::DetectGrasps) bounds what detection on a reconstruction can reach.
#ifndef NGF_SIM_GROUND_TRUTH_MESH_H_
#define NGF_SIM_GROUND_TRUTH_MESH_H_

#include <memory>

#include "absl/status/statusor.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/sim/ground_truth.h"
#include "ngf/sim/sim_world.h"

namespace ngf::sim {

// The objects and the table of `world` in W, with vertex normals and the scalar "graspness": the
// point graspness (paper Eq. 1) of the nearest label point within `max_distance_m`, 0 beyond it
// (the table), divided by the largest label graspness of the scene so that it spans [0, 1] like
// the per-view normalised targets the field learns. InvalidArgument for a non-positive distance.
absl::StatusOr<std::shared_ptr<const TriangleMesh>> GroundTruthGraspnessMesh(
    const SimWorld& world, const SceneGroundTruth& truth, double max_distance_m = 0.01);

}  // namespace ngf::sim

#endif  // NGF_SIM_GROUND_TRUTH_MESH_H_
