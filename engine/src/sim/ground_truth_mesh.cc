#include "ngf/sim/ground_truth_mesh.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "ngf/core/status.h"
#include "ngf/geometry/mesh_ops.h"

namespace ngf::sim {

absl::StatusOr<std::shared_ptr<const TriangleMesh>> GroundTruthGraspnessMesh(
    const SimWorld& world, const SceneGroundTruth& truth, double max_distance_m) {
  if (!(max_distance_m > 0) || !std::isfinite(max_distance_m)) {
    return InvalidArgument("GroundTruthGraspnessMesh: max_distance_m=", max_distance_m,
                           " must be positive");
  }
  auto mesh = std::make_shared<TriangleMesh>(world.SceneMesh(/*include_table=*/true));
  if (!mesh->has_normals()) geometry::ComputeVertexNormals(mesh.get());
  const geometry::PointIndex& labels = truth.label_points_W();
  float scene_max = 0;
  for (size_t i = 0; i < labels.size(); ++i) {
    scene_max = std::max(scene_max, truth.label_graspness(i));
  }
  std::vector<float> g(mesh->num_vertices(), 0.0f);
  if (scene_max > 0) {
    for (size_t v = 0; v < g.size(); ++v) {
      const int64_t k =
          labels.Nearest(mesh->vertices[v], nullptr, static_cast<float>(max_distance_m));
      if (k >= 0) g[v] = truth.label_graspness(static_cast<size_t>(k)) / scene_max;
    }
  }
  mesh->vertex_scalars.emplace_back("graspness", std::move(g));
  return std::shared_ptr<const TriangleMesh>(std::move(mesh));
}

}  // namespace ngf::sim
