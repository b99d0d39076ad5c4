// Marching cubes on a scalar field sampled through a batch callback.
//
// Two extractors produce the same kind of mesh:
//  - MarchingCubesDense: the slow, obviously-correct reference. Samples every
//    vertex of the grid, then walks every cell in order with two-slice edge
//    caches.
//  - MarchingCubesNearSurface: the fast path for the mapper's mesh refresh.
//    It samples a coarse grid first and samples the fine grid only inside the
//    coarse cells where the surface can be. When the band is safe for the
//    field (see NearSurfaceOptions::band), its mesh equals the dense one:
//    the same vertex positions bit for bit and the same triangles. Only the
//    order of the vertices and faces differs.
//
// Grid. The cells are cubes of side `voxel_size_m`. The grid starts at
// bounds.min. Axis a has n_a = ceil(size_a / voxel − 1e-3) cells (at least 1),
// so it covers the bounds. It may stick out past bounds.max by less than one
// voxel; the 1e-3 tolerance stops float rounding from adding a spare layer.
// Vertex (i, j, k) lies at bounds.min + voxel·(i, j, k), computed in double.
// The field is sampled at exactly those points, given as float.
//
// Values. Corner c counts as "inside" (occupied) when value(c) < iso, and as
// "outside" (free space) when value(c) ≥ iso. A non-finite value (NaN or ±inf)
// means "unknown / outside the field's domain": any cell with a non-finite
// corner produces no triangles. The mesh is open along such regions.
//
// Output mesh (world frame W when the field is in W, metres):
//  - One vertex per grid edge that a triangle uses. A vertex is shared by
//    every triangle that uses its edge, so the mesh is indexed and watertight
//    wherever the surface stays away from the grid boundary and from unknown
//    values. Every interior edge then belongs to exactly two triangles.
//  - The vertex is placed where the linear interpolation of the two endpoint
//    values equals iso.
//  - Faces are counter-clockwise seen from the outside: the geometric normal
//    (v1 − v0) × (v2 − v0) points towards larger values (free space for a
//    TSDF that is positive in free space).
//  - Normals are filled only when options.compute_normals is set: the
//    normalised field gradient from central differences (6 extra samples per
//    vertex). A vertex whose gradient is zero or not finite falls back to its
//    area-weighted face normal. For normals at no sampling cost, call
//    ComputeVertexNormals (mesh_ops.h) on the result.
//  - No colours and no scalars.
//  - The output is deterministic and does not depend on the number of
//    threads.
//
// Cube convention (used by the case table; Lorensen & Cline / Bourke
// numbering). Corner c sits at offset kMcCornerOffset[c] from the cell's
// lowest vertex:
//   0 (0,0,0)  1 (1,0,0)  2 (1,1,0)  3 (0,1,0)
//   4 (0,0,1)  5 (1,0,1)  6 (1,1,1)  7 (0,1,1)
// Edge e joins corners kMcEdgeCorners[e]:
//   0: 0-1   1: 1-2   2: 2-3   3: 3-0   (bottom, z = 0)
//   4: 4-5   5: 5-6   6: 6-7   7: 7-4   (top, z = 1)
//   8: 0-4   9: 1-5  10: 2-6  11: 3-7   (vertical)
// The case index has bit c set when corner c is inside (value < iso).
//
// How the table is built (marching_cubes_tables.cc). It is generated in code
// from these rules, not copied:
//  - Each face of the cube gets isoline segments from its 4 corner signs
//    alone. A face whose corners alternate in sign (an ambiguous face) always
//    gets two segments, each cutting off one inside corner: inside corners
//    are kept apart, and free space joins across the face. Two cells that
//    share a face therefore cut it the same way, and no cracks appear.
//  - The segments join into closed loops on the cube's surface. Each loop is
//    triangulated as one disk, with no new vertices. The triangulation is the
//    one of least area (measured with the edge midpoints) among those with no
//    diagonal lying in a cube face. Such a diagonal would be shared with the
//    cell next door and could make an edge non-manifold.
// Each case has at most 5 triangles.
//
// Thread safety. Both extractors call `fn` from several TBB worker threads at
// once, each call with its own batch. `fn` must be safe to call concurrently.
// It must also be a pure function of each point: the value of a point must
// not depend on the other points in the batch or on the batch size. Only then
// do the dense and near-surface meshes agree exactly. The extractors
// themselves are reentrant.
#ifndef NGF_GEOMETRY_MARCHING_CUBES_H_
#define NGF_GEOMETRY_MARCHING_CUBES_H_

#include <array>
#include <cstdint>
#include <functional>
#include <optional>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/core/types.h"

namespace ngf::geometry {

// Fills values[i] with the field at points[i] (both spans have the same
// length, between 1 and the batch size). Called concurrently from several
// threads with different batches. See the thread-safety note above.
using ScalarFieldFn = std::function<void(absl::Span<const Vec3f> points, absl::Span<float> values)>;

// ---------------------------------------------------------------------------
// Cube convention and case table.

inline constexpr int kMcCornerOffset[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                              {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
inline constexpr int kMcEdgeCorners[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                              {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
inline constexpr int kMcMaxTrianglesPerCase = 5;

struct McCase {
  uint8_t num_triangles = 0;
  // Edge ids of each triangle, counter-clockwise seen from the outside.
  std::array<std::array<uint8_t, 3>, kMcMaxTrianglesPerCase> triangles{};
  // Bit e is set when edge e has one inside and one outside corner. These are
  // exactly the edges the triangles use.
  uint16_t edge_mask = 0;
};

// The 256 cases, indexed by case index. Built once on first use; thread-safe.
const std::array<McCase, 256>& MarchingCubesTable();

// ---------------------------------------------------------------------------
// Grid, options, statistics.

struct McGrid {
  Vec3d origin = Vec3d::Zero();  // vertex (0, 0, 0) = bounds.min, metres
  double voxel_size_m = 0.0;
  Vec3i cells = Vec3i::Zero();  // cells per axis; the grid has cells + 1 vertices per axis

  int64_t num_vertices() const {
    return int64_t{cells.x() + 1} * (cells.y() + 1) * (cells.z() + 1);
  }
  int64_t num_cells() const { return int64_t{cells.x()} * cells.y() * cells.z(); }
  Vec3f Vertex(int64_t i, int64_t j, int64_t k) const;
};

// At most this many grid vertices (dense evaluations).
inline constexpr int64_t kMcMaxGridVertices = 1'000'000'000;

// Checks the inputs and builds the grid described at the top of this file.
// Errors (InvalidArgument) name the offending value: the voxel size is not
// finite or not > 0; the bounds are empty, inverted or not finite; the grid
// has more than kMcMaxGridVertices vertices.
absl::StatusOr<McGrid> MakeMarchingCubesGrid(const Bounds3f& bounds, float voxel_size_m);

struct MarchingCubesOptions {
  float iso = 0.0f;  // the surface is value == iso (field units); must be finite
  // Vertex normals from the field gradient, sampled at p ± h·e_a with
  // h = normal_step_m, or voxel/2 when normal_step_m ≤ 0.
  bool compute_normals = false;
  float normal_step_m = 0.0f;
  // Largest number of points in one call of the field (≥ 1).
  int batch_size = 8192;
};

struct NearSurfaceOptions : MarchingCubesOptions {
  // The coarse grid has a vertex every `coarse_factor` fine vertices, so a
  // coarse cell is coarse_factor³ fine cells. Must be in [1, 16]. The last
  // coarse cell on an axis may be thinner when the fine cell count is not a
  // multiple of the factor.
  int coarse_factor = 4;
  // A coarse cell is "active", and meshed at fine resolution, when its
  // corners give one of these:
  //   (a) some finite corner with |value − iso| < band;
  //   (b) corners on both sides of iso;
  //   (c) some corners finite and some not. This is conservative: unknown
  //       corners could hide the surface.
  // A cell whose 8 corners are all non-finite is skipped. That assumes no
  // finite island smaller than a coarse cell inside an unknown region.
  //
  // Why this is exact. Say the field is L-Lipschitz (L in value units per
  // metre). Every point of a coarse cell of side s lies within s·√3/2 of
  // some corner. So a cell without (a) and (b) holds no point with
  // value = iso if band > L·s·√3/2 (NearSurfaceSafeBand). Then it holds no
  // fine sign change either, and the fine-cell meshing reproduces the dense
  // mesh.
  //
  // Default: when unset, band = band_safety · NearSurfaceSafeBand(
  // lipschitz_per_m, voxel, coarse_factor). The default lipschitz_per_m = 25
  // /m is 1/τ for a TSDF in units of the truncation τ = 0.04 m, for both the
  // exact truncated SDF and tanh(d/τ). With the 5 mm voxel and factor 4 (a
  // 2 cm coarse cell) the safe band is 25 · 0.02 · √3/2 = 0.433. The safety
  // factor 1.75 makes the default 0.758. That allows a learned field whose
  // gradient overshoots 1/τ by up to 75 %.
  // The band is measured from iso: for a field saturating at ±1 and iso ≠ 0,
  // the saturated side stays active unless 1 − |iso| ≥ band.
  // Set `band` for a field in other units (e.g. 1.0 · 0.0173 for an SDF in
  // metres at the same grid). band = 0 keeps only the sign-change test.
  std::optional<float> band;
  float lipschitz_per_m = 25.0f;
  float band_safety = 1.75f;
  // Refine an active coarse cell by halving before sampling all of its fine
  // vertices. Sub-cell sizes go c, c/2, c/4, … (halving while even), then 1
  // fine cell. At each size s' > 1, the children of the active sub-cells are
  // sampled at their corners and kept only if they pass the same test. The
  // band is scaled to their size: band · s'/c. That is exact for the same
  // reason as above, since the safe band is proportional to the cell size.
  // Only the fine cells inside the sub-cells kept at the last size are
  // sampled and meshed. The mesh is the same with or without refinement;
  // refinement needs fewer field samples. On the tabletop benchmark
  // (bench/macro/mc_bench.cc) it cuts them by about 38 % at the default
  // settings. With false, every fine vertex of every active coarse cell is
  // sampled.
  bool hierarchical = true;
};

// L · (coarse cell side) · √3/2. Above this value the band is exact for an
// L-Lipschitz field.
float NearSurfaceSafeBand(float lipschitz_per_m, float voxel_size_m, int coarse_factor);

struct MarchingCubesStats {
  Vec3i cells = Vec3i::Zero();       // fine grid cells per axis
  int64_t field_evaluations = 0;     // all points passed to the field (sum of the three below)
  int64_t coarse_evaluations = 0;    // near-surface: coarse grid vertices
  int64_t fine_evaluations = 0;      // fine grid vertices (dense: all of them)
  int64_t normal_evaluations = 0;    // central-difference samples (6 per vertex)
  int64_t coarse_cells = 0;          // near-surface: coarse cells in the grid
  int64_t active_coarse_cells = 0;   // near-surface: coarse cells that pass the band test
  int64_t active_refined_cells = 0;  // hierarchical: sub-cells kept at the last size > 1
  int64_t fine_cells_visited = 0;    // fine cells classified
  float band = 0.0f;                 // near-surface: band used
  int64_t vertices = 0;
  int64_t triangles = 0;
  // Wall-clock ms per stage. Dense uses fine_eval_ms, mc_ms and normals_ms.
  double coarse_eval_ms = 0.0;  // coarse field samples
  double select_ms = 0.0;       // activity test and block allocation
  double fine_eval_ms = 0.0;    // fine field samples (incl. choosing which vertices to sample)
  double mc_ms = 0.0;           // classification, vertex numbering, vertices, triangles
  double normals_ms = 0.0;
  double total_ms = 0.0;
};

// ---------------------------------------------------------------------------
// Extractors. Both return InvalidArgument for bad inputs: a bad grid (see
// MakeMarchingCubesGrid), an empty fn, a non-finite iso, batch_size < 1, and
// (near-surface) coarse_factor outside [1, 16] or a negative or NaN band.
// `stats`, when non-null, is overwritten.

// Reference: samples all grid vertices (parallel batches), then runs serial
// marching cubes with two-slice edge caches. It holds all values in memory
// (4 bytes per vertex). Vertices come in the order they are first used in a
// z-, y-, x-major scan of the cells; faces come in cell order.
absl::StatusOr<TriangleMesh> MarchingCubesDense(const ScalarFieldFn& fn, const Bounds3f& bounds,
                                                float voxel_size_m, float iso = 0.0f);
absl::StatusOr<TriangleMesh> MarchingCubesDense(const ScalarFieldFn& fn, const Bounds3f& bounds,
                                                float voxel_size_m,
                                                const MarchingCubesOptions& options,
                                                MarchingCubesStats* stats = nullptr);

// Fast path. The work goes in stages:
//   1. sample the coarse grid;
//   2. select the active coarse cells (see NearSurfaceOptions::band);
//   3. sample the fine vertices of the active cells. With hierarchical (the
//      default), only those of the refined sub-cells that stay active are
//      sampled. Each vertex is sampled at most once: the samples are
//      deduplicated between neighbouring cells, and coarse vertices are
//      reused;
//   4. run marching cubes on those fine cells, with the same table and the
//      same vertex placement as the dense reference.
// The heavy stages run in parallel (TBB) over chunks of active coarse cells, or of
// their value blocks, taken in z-, y-, x-major order. Samples and vertices are
// shared through per-block bitmasks. Each mask is split into 8 parts, one per
// neighbouring coarse cell that may write it, so each word has a single
// writer: no locks and no atomics. Vertex numbers come from prefix sums in
// block order. So there are no races, and the output order is fixed: vertices
// by block in linear order, faces by active coarse cell. Memory grows with the
// number of active coarse cells, not with the fine grid.
absl::StatusOr<TriangleMesh> MarchingCubesNearSurface(const ScalarFieldFn& fn,
                                                      const Bounds3f& bounds, float voxel_size_m,
                                                      const NearSurfaceOptions& options = {},
                                                      MarchingCubesStats* stats = nullptr);

}  // namespace ngf::geometry

#endif  // NGF_GEOMETRY_MARCHING_CUBES_H_
