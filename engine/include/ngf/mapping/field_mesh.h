// The mapper's mesh refresh (DESIGN §3 step 2): the field's TSDF zero level as
// a triangle mesh in W, with per-vertex graspness and appearance.
//
// ExtractFieldMesh:
//  1. marching cubes at `voxel_size_m` over the field's (enlarged) bounds,
//     evaluating the TSDF only near the surface
//     (geometry::MarchingCubesNearSurface: coarse pass, refine the cells near
//     the zero level, shared-vertex cache; the mesh equals the dense one for a
//     field within the band's Lipschitz bound);
//  2. optionally culls what no keyframe saw, like ActiveNGF's cull_mesh: a face
//     is kept when each of its vertices projects inside the image and in front
//     of at least one keyframe camera (no depth test). Vertices no face uses
//     are dropped. Without keyframes nothing is culled;
//  3. per vertex: the field's graspness (raw decoder output) in the vertex
//     scalar "graspness", the appearance decoder's colour in `colors`, and
//     area-weighted vertex normals.
// The output is deterministic and independent of the thread count.
//
// Thread safety: reads the field only (const); must not overlap a mutation of
// the field (an Adam step, a load).
#ifndef NGF_MAPPING_FIELD_MESH_H_
#define NGF_MAPPING_FIELD_MESH_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/field/field.h"
#include "ngf/field/folded_branch.h"
#include "ngf/geometry/marching_cubes.h"
#include "ngf/mapping/keyframes.h"

namespace ngf::mapping {

inline constexpr char kGraspnessProperty[] = "graspness";

struct FieldMeshConfig {
  float voxel_size_m = 0.005f;  // DESIGN §4 meshing resolution
  int coarse_factor = 4;        // coarse cell = 4 voxels (2 cm)
  bool cull_unobserved = true;
  absl::Status Validate() const;
};

struct FieldMeshStats {
  geometry::MarchingCubesStats mc;
  int64_t culled_faces = 0;
  int64_t vertices = 0, faces = 0;
  double mc_ms = 0, cull_ms = 0, attributes_ms = 0, total_ms = 0;
};

// The TSDF (geometry head, tanh, units of τ) of a folded geometry branch
// (field/folded_branch.h) as a marching-cubes field callback. `geometry` must
// outlive the callback.
geometry::ScalarFieldFn FieldTsdfFn(const field::FoldedBranch& geometry);

// `folded_geometry`, when given, must be the geometry branch of `field` folded
// as it is now (the mapper keeps one, Mapper::folded_geometry); null folds it
// here (≈ 9 ms: a new buffer).
absl::StatusOr<TriangleMesh> ExtractFieldMesh(const field::NeuralGraspnessField& field,
                                              absl::Span<const Keyframe> keyframes,
                                              const FieldMeshConfig& config,
                                              FieldMeshStats* stats = nullptr,
                                              const field::FoldedBranch* folded_geometry = nullptr);

// The graspness colour map used for exports: TurboColor (core/colormap.h) of g
// clamped to [0, 1], so 0 is dark blue and 1 dark red; NaN maps to grey.
Rgb8 GraspnessColor(float g);

// A copy of `mesh` whose colours show its "graspness" scalar through
// GraspnessColor (the scalar itself is kept). InvalidArgument when the mesh has
// no "graspness" property.
absl::StatusOr<TriangleMesh> ColorByGraspness(const TriangleMesh& mesh);

}  // namespace ngf::mapping

#endif  // NGF_MAPPING_FIELD_MESH_H_
