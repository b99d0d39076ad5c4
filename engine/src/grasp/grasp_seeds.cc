#include "ngf/grasp/grasp_seeds.h"

#include <cmath>
#include <utility>

#include "ngf/core/status.h"
#include "ngf/geometry/farthest_point.h"
#include "ngf/geometry/mesh_ops.h"

namespace ngf::grasp {

absl::Status GraspSeedConfig::Validate() const {
  if (!(std::isfinite(threshold) && threshold >= 0 && threshold <= 1)) {
    return InvalidArgument("GraspSeedConfig.threshold=", threshold, ": must be in [0, 1]");
  }
  if (max_seeds < 1 || max_seeds > 1000000) {
    return InvalidArgument("GraspSeedConfig.max_seeds=", max_seeds, ": must be in [1, 1000000]");
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<GraspSeed>> SampleGraspSeeds(const TriangleMesh& mesh_W,
                                                        const GraspSeedConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  const std::vector<float>* g = mesh_W.FindScalar("graspness");
  if (g == nullptr) return InvalidArgument("grasp seeds: the mesh has no 'graspness' scalar");
  if (g->size() != mesh_W.vertices.size()) {
    return InvalidArgument("grasp seeds: 'graspness' has ", g->size(), " values for ",
                           mesh_W.vertices.size(), " vertices");
  }
  // Candidates, and the most graspable one to start from.
  std::vector<uint32_t> candidates;
  std::vector<Vec3f> points;
  size_t start = 0;
  for (size_t i = 0; i < g->size(); ++i) {
    const float x = (*g)[i];
    if (!std::isfinite(x))
      return InvalidArgument("grasp seeds: graspness of vertex ", i, " is ", x);
    if (x < config.threshold) continue;
    if (candidates.empty() || x > (*g)[candidates[start]]) start = candidates.size();
    candidates.push_back(static_cast<uint32_t>(i));
    points.push_back(mesh_W.vertices[i]);
  }
  std::vector<GraspSeed> seeds;
  if (candidates.empty()) return seeds;
  NGF_ASSIGN_OR_RETURN(
      const std::vector<uint32_t> chosen,
      geometry::FarthestPointSample(points, config.max_seeds, static_cast<uint32_t>(start)));
  std::vector<Vec3f> computed_normals;
  const std::vector<Vec3f>* normals = &mesh_W.normals;
  if (mesh_W.normals.size() != mesh_W.vertices.size()) {
    TriangleMesh copy;
    copy.vertices = mesh_W.vertices;
    copy.faces = mesh_W.faces;
    geometry::ComputeVertexNormals(&copy);
    computed_normals = std::move(copy.normals);
    normals = &computed_normals;
  }
  seeds.reserve(chosen.size());
  for (uint32_t c : chosen) {
    const uint32_t v = candidates[c];
    seeds.push_back({mesh_W.vertices[v], (*normals)[v], (*g)[v], v});
  }
  return seeds;
}

}  // namespace ngf::grasp
