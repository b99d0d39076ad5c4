// Signed distance grids of triangle meshes on SDFGen's grid (the `SDFGen
// mesh.obj 100 5` of GraspNet-1Billion's dex-net models), and the check of a
// grid against its mesh.
//
// Grid (SdfGenGridFor, SDFGen's arithmetic in float32): dx = longest side of
// the vertex bounding box / (dim − 2·padding); the grid is a dim³ cube
// centred on the box centre, origin = centre − (dim·dx)/2; origin and dx are
// then rounded to the 6 digits the file stores.
//
// Values (ComputeSdf): the exact distance to the mesh (Embree point queries)
// for nodes within `exact_band_cells` of the surface; farther nodes get the
// distance to a neighbour's closest surface point, propagated by fast
// sweeping (8 directions, twice), an upper bound that is exact for most
// nodes (SDFGen does the same with closest triangles). Sign: a node is
// inside (negative) when the first surface crossing after it is back-facing
// (the ray leaves the material there) along at least two of +x, +y and +z
// (a ray grazing a vertex or an edge may miss a crossing). Unlike SDFGen's
// crossing parity this is local, so a hole elsewhere in the mesh does not
// flip a whole row; it needs consistently outward-wound faces (ngf's object
// meshes are). Values are rounded with RoundToSdfText, so the
// grid equals the file io::WriteSdf writes of it.
//
// Cost: one Embree point query per node in the band, one ray per grid row
// per crossing, and the sweeps: ~0.3 s for a 100³ grid on 2 cores.
// Thread safety: pure functions; TBB inside.
#ifndef NGF_GEOMETRY_SDF_FROM_MESH_H_
#define NGF_GEOMETRY_SDF_FROM_MESH_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/sdf_grid.h"
#include "ngf/core/triangle_mesh.h"

namespace ngf::geometry {

struct SdfOptions {
  int dim = 100;    // grid side (SDFGen's <dim>)
  int padding = 5;  // SDFGen's <padding>: dx = extent / (dim − 2·padding)
  double exact_band_cells = 3.0;
};

// The grid geometry (dims, origin, dx; no values) SDFGen gives `mesh`.
// InvalidArgument for dim < 2, padding < 1, 2·padding ≥ dim, or a mesh
// without vertices or with a zero extent.
absl::StatusOr<SdfGrid> SdfGenGridFor(const TriangleMesh& mesh, const SdfOptions& options = {});

// The signed distance grid of `mesh` (see the file comment). Fails on an
// invalid or empty mesh or bad options.
absl::StatusOr<SdfGrid> ComputeSdf(const TriangleMesh& mesh, const SdfOptions& options = {});

// How a grid agrees with its mesh.
struct SdfMeshCheck {
  bool grid_matches = false;  // dims, origin and dx equal SdfGenGridFor(mesh) (to 6 digits)
  std::string grid_mismatch;  // what differs, when not
  // Nodes more than 1.5 cells from the surface whose sign disagrees with an
  // inside test along another direction (first crossing along −z back-facing).
  size_t sign_checked = 0;
  size_t sign_mismatches = 0;
  // |value| against the exact surface distance at nodes within one cell.
  size_t near_checked = 0;
  double max_near_error = 0;  // mesh units
  double dx = 0;              // the grid's
  // Problems under the default tolerances: grid mismatch, > 0.5 % sign
  // mismatches, near error > 0.25·dx. Empty when the grid is sound.
  std::vector<std::string> Problems() const;
};
absl::StatusOr<SdfMeshCheck> CheckSdfAgainstMesh(const SdfGrid& grid, const TriangleMesh& mesh,
                                                 const SdfOptions& options = {});

}  // namespace ngf::geometry

#endif  // NGF_GEOMETRY_SDF_FROM_MESH_H_
