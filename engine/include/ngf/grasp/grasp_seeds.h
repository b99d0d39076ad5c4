// Neural graspness sampling (paper Eq. 7, DESIGN §3 Detect): the seeds grasp synthesis starts
// from. The vertices of the reconstructed mesh whose field graspness reaches a threshold are
// thinned by farthest-point sampling to a fixed count, starting from the most graspable vertex.
#ifndef NGF_GRASP_GRASP_SEEDS_H_
#define NGF_GRASP_GRASP_SEEDS_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/core/triangle_mesh.h"

namespace ngf::grasp {

struct GraspSeedConfig {
  float threshold = 0.1f;  // T: graspness at or above which a vertex is a candidate
  int max_seeds = 1024;    // FPS target count (the paper's 1024)

  // InvalidArgument naming the field: threshold finite in [0, 1], max_seeds in [1, 1e6].
  absl::Status Validate() const;
};

struct GraspSeed {
  Vec3f point_W;    // the vertex, in the mesh's frame (W for Scene::mesh())
  Vec3f normal_W;   // unit outward normal at the vertex (zero where the mesh has none)
  float graspness;  // the vertex's graspness
  uint32_t vertex;  // its index in the mesh
};

// Seeds of `mesh_W`, whose per-vertex graspness is the vertex scalar named `graspness` (as
// Scene::mesh() and mesh_graspness.ply carry it). At most max_seeds, in FPS order, the first the
// highest-graspness candidate (lowest index on a tie). Empty when no vertex reaches the
// threshold. Normals are the mesh's, or area-weighted ones when it has none. InvalidArgument
// when the mesh has no `graspness` scalar, or one with a non-finite value (naming the vertex).
absl::StatusOr<std::vector<GraspSeed>> SampleGraspSeeds(const TriangleMesh& mesh_W,
                                                        const GraspSeedConfig& config = {});

}  // namespace ngf::grasp

#endif  // NGF_GRASP_GRASP_SEEDS_H_
