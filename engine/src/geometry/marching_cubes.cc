// Dense reference and near-surface marching cubes (contract in
// marching_cubes.h). The two extractors share the case table, the case-index
// rule and the vertex-placement function below. The placement function is
// compiled once (noinline), so both paths compute bit-identical positions.
#include "ngf/geometry/marching_cubes.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"

namespace ngf::geometry {
namespace {

constexpr uint32_t kNoVertex = std::numeric_limits<uint32_t>::max();
constexpr int kMaxCoarseFactor = 16;

// The axis of each cube edge and the offset of its lower corner.
struct EdgeGeom {
  int axis;
  int low[3];
};

constexpr std::array<EdgeGeom, 12> MakeEdgeGeom() {
  std::array<EdgeGeom, 12> out{};
  for (int e = 0; e < 12; ++e) {
    const int* a = kMcCornerOffset[kMcEdgeCorners[e][0]];
    const int* b = kMcCornerOffset[kMcEdgeCorners[e][1]];
    int axis = 0;
    for (int d = 0; d < 3; ++d) {
      if (a[d] != b[d]) axis = d;
    }
    out[e].axis = axis;
    for (int d = 0; d < 3; ++d) out[e].low[d] = a[d] < b[d] ? a[d] : b[d];
  }
  return out;
}
constexpr std::array<EdgeGeom, 12> kEdgeGeom = MakeEdgeGeom();

// The case index of a cell from its 8 corner values (bit c = corner c is
// inside, value < iso). False when a value is not finite: no triangles.
inline bool CaseIndex(const float (&v)[8], float iso, int* index) {
  int c = 0;
  for (int b = 0; b < 8; ++b) {
    if (!std::isfinite(v[b])) return false;
    c |= static_cast<int>(v[b] < iso) << b;
  }
  *index = c;
  return true;
}

// The vertex on the grid edge from vertex (i, j, k) to its neighbour along
// `axis`, with values v0 (lower end) and v1 (upper end) on opposite sides of
// iso. Shared by both extractors and deliberately not inlined, so that the
// floating-point code is one and the same.
[[gnu::noinline]] Vec3f EdgeVertex(const McGrid& g, int64_t i, int64_t j, int64_t k, int axis,
                                   float v0, float v1, float iso) {
  const double t = (static_cast<double>(iso) - v0) / (static_cast<double>(v1) - v0);
  double p[3] = {g.origin.x() + g.voxel_size_m * static_cast<double>(i),
                 g.origin.y() + g.voxel_size_m * static_cast<double>(j),
                 g.origin.z() + g.voxel_size_m * static_cast<double>(k)};
  p[axis] += t * g.voxel_size_m;
  return Vec3f(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]));
}

// Evaluates fn at point_at(l) for l in [0, count) into out[l], in parallel
// batches of at most `batch` points.
template <typename PointAt>
void EvaluateParallel(const ScalarFieldFn& fn, int64_t count, int batch, const PointAt& point_at,
                      float* out) {
  if (count <= 0) return;
  const int64_t num_batches = (count + batch - 1) / batch;
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, num_batches, 1),
                    [&](const tbb::blocked_range<int64_t>& r) {
                      std::vector<Vec3f> points;
                      for (int64_t b = r.begin(); b < r.end(); ++b) {
                        const int64_t lo = b * batch;
                        const int64_t hi = std::min(count, lo + batch);
                        points.resize(hi - lo);
                        for (int64_t l = lo; l < hi; ++l) points[l - lo] = point_at(l);
                        fn(absl::MakeConstSpan(points), absl::MakeSpan(out + lo, hi - lo));
                      }
                    });
}

absl::Status CheckCommon(const ScalarFieldFn& fn, const MarchingCubesOptions& o) {
  if (!fn) return InvalidArgument("marching cubes: the field callback is empty");
  if (!std::isfinite(o.iso)) {
    return InvalidArgument("marching cubes: iso must be finite, got ", o.iso);
  }
  if (o.batch_size < 1) {
    return InvalidArgument("marching cubes: batch_size must be >= 1, got ", o.batch_size);
  }
  if (!std::isfinite(o.normal_step_m)) {
    return InvalidArgument("marching cubes: normal_step_m must be finite, got ", o.normal_step_m);
  }
  return absl::OkStatus();
}

// Field-gradient normals (see marching_cubes.h), in place.
void AddFieldNormals(const ScalarFieldFn& fn, const McGrid& g, const MarchingCubesOptions& o,
                     TriangleMesh* mesh, MarchingCubesStats* st) {
  Timer timer;
  const float h = o.normal_step_m > 0 ? o.normal_step_m : static_cast<float>(g.voxel_size_m / 2);
  const int64_t nv = static_cast<int64_t>(mesh->vertices.size());
  std::vector<float> samples(6 * nv);
  EvaluateParallel(
      fn, 6 * nv, o.batch_size,
      [&](int64_t l) {
        Vec3f p = mesh->vertices[l / 6];
        const int s = static_cast<int>(l % 6);
        p[s / 2] += (s % 2 == 0) ? -h : h;
        return p;
      },
      samples.data());
  mesh->normals.assign(nv, Vec3f::Zero());
  bool any_invalid = false;
  std::vector<uint8_t> invalid(nv, 0);
  for (int64_t v = 0; v < nv; ++v) {
    const float* s = &samples[6 * v];
    const Vec3f grad(s[1] - s[0], s[3] - s[2], s[5] - s[4]);
    const float len = grad.norm();
    if (std::isfinite(len) && len > 0.0f) {
      mesh->normals[v] = grad / len;
    } else {
      invalid[v] = 1;
      any_invalid = true;
    }
  }
  if (any_invalid) {
    // Area-weighted face normals for the vertices without a gradient.
    std::vector<Vec3d> acc(nv, Vec3d::Zero());
    for (const Triangle& f : mesh->faces) {
      if (!invalid[f[0]] && !invalid[f[1]] && !invalid[f[2]]) continue;
      const Vec3d a = mesh->vertices[f[0]].cast<double>();
      const Vec3d c =
          (mesh->vertices[f[1]].cast<double>() - a).cross(mesh->vertices[f[2]].cast<double>() - a);
      for (uint32_t i : f) acc[i] += c;
    }
    for (int64_t v = 0; v < nv; ++v) {
      if (!invalid[v]) continue;
      const double len = acc[v].norm();
      if (len > 0.0) mesh->normals[v] = (acc[v] / len).cast<float>();
    }
  }
  st->normal_evaluations = 6 * nv;
  st->normals_ms = timer.ElapsedMs();
}

absl::Status TooManyVertices(int64_t n) {
  return absl::ResourceExhaustedError(absl::StrCat("marching cubes: the mesh would have ", n,
                                                   " vertices, more than 32-bit indices allow"));
}

}  // namespace

// Not inlined for the same reason as EdgeVertex: one copy of the arithmetic
// (GCC contracts a + b·c into FMA in C++ mode), so sample points agree.
[[gnu::noinline]] Vec3f McGrid::Vertex(int64_t i, int64_t j, int64_t k) const {
  return Vec3f(static_cast<float>(origin.x() + voxel_size_m * static_cast<double>(i)),
               static_cast<float>(origin.y() + voxel_size_m * static_cast<double>(j)),
               static_cast<float>(origin.z() + voxel_size_m * static_cast<double>(k)));
}

absl::StatusOr<McGrid> MakeMarchingCubesGrid(const Bounds3f& bounds, float voxel_size_m) {
  if (!std::isfinite(voxel_size_m) || !(voxel_size_m > 0.0f)) {
    return InvalidArgument("marching cubes: voxel_size_m must be finite and > 0, got ",
                           voxel_size_m);
  }
  if (absl::Status s = bounds.Validate(); !s.ok()) return Annotate(s, "marching cubes");
  McGrid g;
  g.origin = bounds.min.cast<double>();
  g.voxel_size_m = voxel_size_m;
  double cells[3];
  double vertices = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double size = static_cast<double>(bounds.max[a]) - static_cast<double>(bounds.min[a]);
    cells[a] = std::max(1.0, std::ceil(size / g.voxel_size_m - 1e-3));
    vertices *= cells[a] + 1.0;
  }
  if (!(vertices <= static_cast<double>(kMcMaxGridVertices))) {
    return InvalidArgument(
        "marching cubes: grid of ", cells[0], " x ", cells[1], " x ", cells[2], " cells (",
        vertices, " vertices) exceeds the limit of ", kMcMaxGridVertices,
        " vertices; voxel_size_m=", voxel_size_m, ", bounds size ", bounds.max.x() - bounds.min.x(),
        " x ", bounds.max.y() - bounds.min.y(), " x ", bounds.max.z() - bounds.min.z(), " m");
  }
  g.cells =
      Vec3i(static_cast<int>(cells[0]), static_cast<int>(cells[1]), static_cast<int>(cells[2]));
  return g;
}

float NearSurfaceSafeBand(float lipschitz_per_m, float voxel_size_m, int coarse_factor) {
  return static_cast<float>(static_cast<double>(lipschitz_per_m) * voxel_size_m * coarse_factor *
                            std::sqrt(3.0) / 2.0);
}

// ---------------------------------------------------------------------------
// Dense reference.

absl::StatusOr<TriangleMesh> MarchingCubesDense(const ScalarFieldFn& fn, const Bounds3f& bounds,
                                                float voxel_size_m, float iso) {
  MarchingCubesOptions options;
  options.iso = iso;
  return MarchingCubesDense(fn, bounds, voxel_size_m, options, nullptr);
}

absl::StatusOr<TriangleMesh> MarchingCubesDense(const ScalarFieldFn& fn, const Bounds3f& bounds,
                                                float voxel_size_m,
                                                const MarchingCubesOptions& options,
                                                MarchingCubesStats* stats) {
  Timer total;
  NGF_RETURN_IF_ERROR(CheckCommon(fn, options));
  NGF_ASSIGN_OR_RETURN(const McGrid g, MakeMarchingCubesGrid(bounds, voxel_size_m));
  MarchingCubesStats st;
  st.cells = g.cells;
  const int64_t nx = g.cells.x(), ny = g.cells.y(), nz = g.cells.z();
  const int64_t nx1 = nx + 1, ny1 = ny + 1;
  const float iso = options.iso;

  // 1. Every grid vertex.
  Timer timer;
  std::vector<float> values(g.num_vertices());
  EvaluateParallel(
      fn, g.num_vertices(), options.batch_size,
      [&](int64_t l) { return g.Vertex(l % nx1, (l / nx1) % ny1, l / (nx1 * ny1)); },
      values.data());
  st.fine_evaluations = g.num_vertices();
  st.fine_eval_ms = timer.ElapsedMs();

  // 2. Serial scan of the cells with two-slice edge caches: x- and y-edges of
  // the vertex layers k and k+1 (slot = layer parity), z-edges of cell layer k.
  timer.Reset();
  const auto& table = MarchingCubesTable();
  auto value = [&](int64_t i, int64_t j, int64_t k) { return values[(k * ny1 + j) * nx1 + i]; };
  std::vector<uint32_t> xe[2] = {std::vector<uint32_t>(nx * ny1, kNoVertex),
                                 std::vector<uint32_t>(nx * ny1, kNoVertex)};
  std::vector<uint32_t> ye[2] = {std::vector<uint32_t>(nx1 * ny, kNoVertex),
                                 std::vector<uint32_t>(nx1 * ny, kNoVertex)};
  std::vector<uint32_t> ze(nx1 * ny1, kNoVertex);
  TriangleMesh mesh;
  for (int64_t k = 0; k < nz; ++k) {
    const int top = static_cast<int>((k + 1) & 1);
    std::fill(xe[top].begin(), xe[top].end(), kNoVertex);
    std::fill(ye[top].begin(), ye[top].end(), kNoVertex);
    std::fill(ze.begin(), ze.end(), kNoVertex);
    for (int64_t j = 0; j < ny; ++j) {
      for (int64_t i = 0; i < nx; ++i) {
        float cv[8];
        for (int c = 0; c < 8; ++c) {
          cv[c] = value(i + kMcCornerOffset[c][0], j + kMcCornerOffset[c][1],
                        k + kMcCornerOffset[c][2]);
        }
        int index;
        if (!CaseIndex(cv, iso, &index)) continue;
        const McCase& mc = table[index];
        if (mc.num_triangles == 0) continue;
        uint32_t ids[12];
        for (int e = 0; e < 12; ++e) {
          if (((mc.edge_mask >> e) & 1) == 0) continue;
          const EdgeGeom& eg = kEdgeGeom[e];
          const int64_t vi = i + eg.low[0], vj = j + eg.low[1], vk = k + eg.low[2];
          const int slot = static_cast<int>(vk & 1);
          uint32_t* cache = eg.axis == 0   ? &xe[slot][vj * nx + vi]
                            : eg.axis == 1 ? &ye[slot][vj * nx1 + vi]
                                           : &ze[vj * nx1 + vi];
          if (*cache == kNoVertex) {
            if (mesh.vertices.size() >= kNoVertex) return TooManyVertices(mesh.vertices.size() + 1);
            const float v0 = value(vi, vj, vk);
            const float v1 = value(vi + (eg.axis == 0), vj + (eg.axis == 1), vk + (eg.axis == 2));
            *cache = static_cast<uint32_t>(mesh.vertices.size());
            mesh.vertices.push_back(EdgeVertex(g, vi, vj, vk, eg.axis, v0, v1, iso));
          }
          ids[e] = *cache;
        }
        for (int t = 0; t < mc.num_triangles; ++t) {
          const auto& tri = mc.triangles[t];
          mesh.faces.push_back({ids[tri[0]], ids[tri[1]], ids[tri[2]]});
        }
      }
    }
  }
  st.fine_cells_visited = g.num_cells();
  st.mc_ms = timer.ElapsedMs();

  if (options.compute_normals) AddFieldNormals(fn, g, options, &mesh, &st);
  st.field_evaluations = st.fine_evaluations + st.normal_evaluations;
  st.vertices = static_cast<int64_t>(mesh.vertices.size());
  st.triangles = static_cast<int64_t>(mesh.faces.size());
  st.total_ms = total.ElapsedMs();
  if (stats != nullptr) *stats = st;
  return mesh;
}

// ---------------------------------------------------------------------------
// Near-surface fast path.

namespace {

// Index arithmetic of the coarse grid and of the value blocks.
//  - Coarse cell K (per axis, K in [0, C)) spans fine vertices
//    [K·c, min(K·c + c, n)]. C = ceil(n / c).
//  - Coarse vertex I (I in [0, C]) is fine vertex min(I·c, n).
//  - Value block b (b in [0, B), B = n / c + 1) owns the fine vertices
//    [b·c, min(b·c + c − 1, n)]. A fine vertex and the grid edges leaving it
//    towards +axis belong to the block of that vertex.
struct Layout {
  McGrid g;
  int c = 4;
  int n[3] = {0, 0, 0};   // fine cells
  int nc[3] = {0, 0, 0};  // coarse cells
  int nb[3] = {0, 0, 0};  // blocks
  int64_t c3 = 64;        // vertices per block
  int vwords = 1;         // 64-bit words of a per-vertex bitmask of a block (c³ bits)
  int ewords = 3;         // 64-bit words of a per-edge bitmask of a block (3·c³ bits)
  std::vector<std::array<uint8_t, 3>> xyz;  // local index -> local (x, y, z)

  explicit Layout(const McGrid& grid, int factor) : g(grid), c(factor) {
    for (int a = 0; a < 3; ++a) {
      n[a] = g.cells[a];
      nc[a] = (n[a] + c - 1) / c;
      nb[a] = n[a] / c + 1;
    }
    c3 = int64_t{c} * c * c;
    vwords = static_cast<int>((c3 + 63) / 64);
    ewords = static_cast<int>((3 * c3 + 63) / 64);
    xyz.resize(c3);
    for (int64_t l = 0; l < c3; ++l) {
      xyz[l] = {static_cast<uint8_t>(l % c), static_cast<uint8_t>(l / c % c),
                static_cast<uint8_t>(l / (int64_t{c} * c))};
    }
  }
  int64_t CoarseVertexLinear(int64_t I, int64_t J, int64_t K) const {
    return (K * (nc[1] + 1) + J) * (nc[0] + 1) + I;
  }
  int64_t CoarseCellLinear(int64_t I, int64_t J, int64_t K) const {
    return (K * nc[1] + J) * nc[0] + I;
  }
  int64_t BlockLinear(int64_t bx, int64_t by, int64_t bz) const {
    return (bz * nb[1] + by) * nb[0] + bx;
  }
  int FineOfCoarse(int axis, int64_t I) const {
    return static_cast<int>(std::min<int64_t>(I * c, n[axis]));
  }
  int64_t num_coarse_vertices() const { return int64_t{nc[0] + 1} * (nc[1] + 1) * (nc[2] + 1); }
  int64_t num_coarse_cells() const { return int64_t{nc[0]} * nc[1] * nc[2]; }
  int64_t num_blocks() const { return int64_t{nb[0]} * nb[1] * nb[2]; }
  // Local index of a vertex inside its block.
  int64_t Local(int64_t lx, int64_t ly, int64_t lz) const { return (lz * c + ly) * c + lx; }
};

// The activity test of NearSurfaceOptions::band.
inline bool CellMayHoldSurface(const float (&v)[8], float iso, float band) {
  int finite = 0, inside = 0;
  bool near = false;
  for (float x : v) {
    if (!std::isfinite(x)) continue;
    ++finite;
    inside += x < iso;
    near = near || std::abs(x - iso) < band;
  }
  if (finite == 0) return false;
  if (finite < 8) return true;
  return near || (inside > 0 && inside < 8);
}

// The sampled fine values, stored per allocated block, and the bitmasks that
// deduplicate samples and edge vertices between neighbouring coarse cells.
//
// Race freedom without atomics: the vertices of block b are touched by the
// coarse cells b − q for the 8 offsets q ∈ {0,1}³ (a cell's vertices on its
// upper faces lie in the next blocks). So a mask that the per-cell passes
// set is split into 8 parts, part q of block b being written only by the task
// of cell b − q. The per-block passes OR the parts.
struct BlockStore {
  std::vector<int32_t> slot_of_block;  // −1 when not allocated
  std::vector<int64_t> block_of_slot;  // linear block index per slot, increasing
  std::vector<float> values;           // slot · c³ + local; NaN until sampled
  std::vector<uint64_t> sampled;       // slot · vwords + w: vertices with a value
  std::vector<uint64_t> wanted;        // (slot · 8 + q) · vwords + w: vertices to sample
  std::vector<uint64_t> edge_parts;    // (slot · 8 + q) · ewords + w: edges with a vertex
  std::vector<uint64_t> edges;         // slot · ewords + w: OR of the 8 parts

  float ValueAt(const Layout& L, int64_t i, int64_t j, int64_t k) const {
    const int64_t slot = slot_of_block[L.BlockLinear(i / L.c, j / L.c, k / L.c)];
    return values[slot * L.c3 + L.Local(i % L.c, j % L.c, k % L.c)];
  }
};

// Where the fine vertices of one active coarse cell live, and (after
// LoadValues) their values as a (c+1)³ brick. Per-thread scratch.
struct CellFrame {
  int K[3] = {0, 0, 0};
  int ext[3] = {0, 0, 0};  // fine cells of this coarse cell per axis (≤ c)
  int32_t slots[8] = {-1, -1, -1, -1, -1, -1, -1, -1};  // bit0: +x block, bit1: +y, bit2: +z
  int stride = 5;                                       // c + 1
  std::vector<float> v;

  void Set(const Layout& L, const BlockStore& store, int64_t coarse_linear) {
    stride = L.c + 1;
    K[0] = static_cast<int>(coarse_linear % L.nc[0]);
    K[1] = static_cast<int>((coarse_linear / L.nc[0]) % L.nc[1]);
    K[2] = static_cast<int>(coarse_linear / (int64_t{L.nc[0]} * L.nc[1]));
    for (int a = 0; a < 3; ++a) ext[a] = std::min(L.c, L.n[a] - K[a] * L.c);
    for (int q = 0; q < 8; ++q) {
      const int bx = K[0] + (q & 1), by = K[1] + ((q >> 1) & 1), bz = K[2] + ((q >> 2) & 1);
      slots[q] = (bx < L.nb[0] && by < L.nb[1] && bz < L.nb[2])
                     ? store.slot_of_block[L.BlockLinear(bx, by, bz)]
                     : -1;
    }
  }
  void LoadValues(const Layout& L, const BlockStore& store) {
    v.resize(static_cast<size_t>(stride) * stride * stride);
    const int run = std::min(ext[0], L.c - 1);  // a in [0, run] lies in one block row
    for (int d = 0; d <= ext[2]; ++d) {
      for (int b = 0; b <= ext[1]; ++b) {
        float* row = &v[(d * stride + b) * stride];
        const float* src = &store.values[Index(L, 0, b, d)];
        for (int a = 0; a <= run; ++a) row[a] = src[a];
        if (ext[0] == L.c) row[L.c] = store.values[Index(L, L.c, b, d)];
      }
    }
  }
  // Block slot and local index of cell vertex (a, b, d), each in [0, c].
  // `q` (optional) receives the block offset: bit0 +x, bit1 +y, bit2 +z.
  void Locate(const Layout& L, int a, int b, int d, int64_t* slot, int64_t* local,
              int* q_out = nullptr) const {
    const int q = (a == L.c) | ((b == L.c) << 1) | ((d == L.c) << 2);
    *slot = slots[q];
    *local = L.Local(a == L.c ? 0 : a, b == L.c ? 0 : b, d == L.c ? 0 : d);
    if (q_out != nullptr) *q_out = q;
  }
  // Index of cell vertex (a, b, d) in BlockStore::values.
  int64_t Index(const Layout& L, int a, int b, int d) const {
    int64_t slot, local;
    Locate(L, a, b, d, &slot, &local);
    return slot * L.c3 + local;
  }
  float At(int a, int b, int d) const { return v[(d * stride + b) * stride + a]; }
  // Case index of fine cell (a, b, d); false = no triangles.
  bool Case(int a, int b, int d, float iso, int* index) const {
    float cv[8];
    for (int c = 0; c < 8; ++c) {
      cv[c] = At(a + kMcCornerOffset[c][0], b + kMcCornerOffset[c][1], d + kMcCornerOffset[c][2]);
    }
    return CaseIndex(cv, iso, index);
  }
  // Slot and edge bit of the grid edge `e` of fine cell (a, b, d).
  void EdgeBit(const Layout& L, int a, int b, int d, int e, int64_t* slot, int64_t* bit,
               int* q = nullptr) const {
    const EdgeGeom& eg = kEdgeGeom[e];
    int64_t local;
    Locate(L, a + eg.low[0], b + eg.low[1], d + eg.low[2], slot, &local, q);
    *bit = local * 3 + eg.axis;
  }
};

// The active sub-cells of size `size` (fine cells) of every active coarse
// cell: per coarse cell a bitmask over (c/size)³ sub-cells, x fastest.
struct LevelMask {
  int size = 1;
  int per_axis = 1;
  int words = 1;
  std::vector<uint64_t> bits;  // active cell a: words [a · words, (a + 1) · words)

  LevelMask(int c, int s, int64_t num_active) : size(s), per_axis(c / s) {
    words = (per_axis * per_axis * per_axis + 63) / 64;
    bits.assign(num_active * words, 0);
  }
  void Set(int64_t a, int idx) { bits[a * words + idx / 64] |= uint64_t{1} << (idx % 64); }
  // Calls f(lo[3], hi[3]) for every active sub-cell of active coarse cell `a`
  // (cell-local fine vertex coordinates; hi is clamped to the cell).
  template <typename F>
  void ForEach(int64_t a, const int (&ext)[3], const F& f) const {
    for (int w = 0; w < words; ++w) {
      uint64_t m = bits[a * words + w];
      while (m != 0) {
        const int idx = w * 64 + std::countr_zero(m);
        m &= m - 1;
        const int lo[3] = {(idx % per_axis) * size, (idx / per_axis % per_axis) * size,
                           idx / (per_axis * per_axis) * size};
        const int hi[3] = {std::min(lo[0] + size, ext[0]), std::min(lo[1] + size, ext[1]),
                           std::min(lo[2] + size, ext[2])};
        f(lo, hi);
      }
    }
  }
};

}  // namespace

absl::StatusOr<TriangleMesh> MarchingCubesNearSurface(const ScalarFieldFn& fn,
                                                      const Bounds3f& bounds, float voxel_size_m,
                                                      const NearSurfaceOptions& options,
                                                      MarchingCubesStats* stats) {
  Timer total;
  NGF_RETURN_IF_ERROR(CheckCommon(fn, options));
  if (options.coarse_factor < 1 || options.coarse_factor > kMaxCoarseFactor) {
    return InvalidArgument("marching cubes: coarse_factor must be in [1, ", kMaxCoarseFactor,
                           "], got ", options.coarse_factor);
  }
  float band;
  if (options.band.has_value()) {
    band = *options.band;
    if (std::isnan(band) || band < 0.0f) {
      return InvalidArgument("marching cubes: band must be >= 0, got ", band);
    }
  } else {
    if (!std::isfinite(options.lipschitz_per_m) || !(options.lipschitz_per_m > 0.0f)) {
      return InvalidArgument("marching cubes: lipschitz_per_m must be finite and > 0, got ",
                             options.lipschitz_per_m);
    }
    if (!std::isfinite(options.band_safety) || !(options.band_safety > 0.0f)) {
      return InvalidArgument("marching cubes: band_safety must be finite and > 0, got ",
                             options.band_safety);
    }
    band = options.band_safety *
           NearSurfaceSafeBand(options.lipschitz_per_m, voxel_size_m, options.coarse_factor);
  }
  NGF_ASSIGN_OR_RETURN(const McGrid g, MakeMarchingCubesGrid(bounds, voxel_size_m));
  const Layout L(g, options.coarse_factor);
  const float iso = options.iso;
  const int batch = options.batch_size;
  const int c = L.c;
  MarchingCubesStats st;
  st.cells = g.cells;
  st.band = band;
  st.coarse_cells = L.num_coarse_cells();

  // 1. Coarse samples.
  Timer timer;
  const int64_t cvx = L.nc[0] + 1, cvy = L.nc[1] + 1;
  std::vector<float> coarse(L.num_coarse_vertices());
  EvaluateParallel(
      fn, L.num_coarse_vertices(), batch,
      [&](int64_t l) {
        return g.Vertex(L.FineOfCoarse(0, l % cvx), L.FineOfCoarse(1, (l / cvx) % cvy),
                        L.FineOfCoarse(2, l / (cvx * cvy)));
      },
      coarse.data());
  st.coarse_evaluations = L.num_coarse_vertices();
  st.coarse_eval_ms = timer.ElapsedMs();

  // 2. Active coarse cells and the blocks their fine vertices live in.
  timer.Reset();
  std::vector<uint8_t> active(L.num_coarse_cells(), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, L.nc[2]), [&](const tbb::blocked_range<int>& r) {
    for (int K = r.begin(); K < r.end(); ++K) {
      for (int J = 0; J < L.nc[1]; ++J) {
        for (int I = 0; I < L.nc[0]; ++I) {
          float v[8];
          for (int q = 0; q < 8; ++q) {
            v[q] = coarse[L.CoarseVertexLinear(I + kMcCornerOffset[q][0], J + kMcCornerOffset[q][1],
                                               K + kMcCornerOffset[q][2])];
          }
          active[L.CoarseCellLinear(I, J, K)] = CellMayHoldSurface(v, iso, band);
        }
      }
    }
  });
  std::vector<int64_t> active_list;
  for (int64_t l = 0; l < L.num_coarse_cells(); ++l) {
    if (active[l]) active_list.push_back(l);
  }
  const int64_t num_active = static_cast<int64_t>(active_list.size());
  st.active_coarse_cells = num_active;

  BlockStore store;
  store.slot_of_block.assign(L.num_blocks(), -1);
  for (int64_t l : active_list) {
    const int I = static_cast<int>(l % L.nc[0]);
    const int J = static_cast<int>((l / L.nc[0]) % L.nc[1]);
    const int K = static_cast<int>(l / (int64_t{L.nc[0]} * L.nc[1]));
    for (int q = 0; q < 8; ++q) {
      const int bx = I + (q & 1), by = J + ((q >> 1) & 1), bz = K + ((q >> 2) & 1);
      if (bx < L.nb[0] && by < L.nb[1] && bz < L.nb[2]) {
        store.slot_of_block[L.BlockLinear(bx, by, bz)] = 0;  // marked; numbered below
      }
    }
  }
  for (int64_t b = 0; b < L.num_blocks(); ++b) {
    if (store.slot_of_block[b] == 0) {
      store.slot_of_block[b] = static_cast<int32_t>(store.block_of_slot.size());
      store.block_of_slot.push_back(b);
    }
  }
  const int64_t num_slots = static_cast<int64_t>(store.block_of_slot.size());
  store.values.assign(num_slots * L.c3, std::numeric_limits<float>::quiet_NaN());
  store.sampled.assign(num_slots * L.vwords, 0);
  store.wanted.assign(num_slots * 8 * L.vwords, 0);
  auto block_coords = [&](int64_t slot, int64_t* bx, int64_t* by, int64_t* bz) {
    const int64_t b = store.block_of_slot[slot];
    *bx = b % L.nb[0];
    *by = (b / L.nb[0]) % L.nb[1];
    *bz = b / (int64_t{L.nb[0]} * L.nb[1]);
  };
  // The coarse vertices are known already: copy them into their blocks.
  tbb::parallel_for(
      tbb::blocked_range<int64_t>(0, num_slots, 256), [&](const tbb::blocked_range<int64_t>& r) {
        for (int64_t s = r.begin(); s < r.end(); ++s) {
          int64_t bx, by, bz;
          block_coords(s, &bx, &by, &bz);
          const int64_t b[3] = {bx, by, bz};
          // Per axis, local coordinates that are coarse vertices:
          // 0 (= b·c) and the clamped end n when it falls in the block.
          int locs[3][2], count[3];
          for (int a = 0; a < 3; ++a) {
            count[a] = 0;
            locs[a][count[a]++] = 0;
            const int64_t end = L.n[a] - b[a] * c;
            if (end > 0 && end < c) locs[a][count[a]++] = static_cast<int>(end);
          }
          for (int z = 0; z < count[2]; ++z) {
            for (int y = 0; y < count[1]; ++y) {
              for (int x = 0; x < count[0]; ++x) {
                const int lx = locs[0][x], ly = locs[1][y], lz = locs[2][z];
                auto coarse_of = [&](int a, int64_t i) {
                  return i == L.n[a] ? int64_t{L.nc[a]} : i / c;
                };
                const int64_t local = L.Local(lx, ly, lz);
                store.values[s * L.c3 + local] = coarse[L.CoarseVertexLinear(
                    coarse_of(0, bx * c + lx), coarse_of(1, by * c + ly),
                    coarse_of(2, bz * c + lz))];
                store.sampled[s * L.vwords + local / 64] |= uint64_t{1} << (local % 64);
              }
            }
          }
        }
      });
  st.select_ms = timer.ElapsedMs();

  // 3. Refinement: sub-cell sizes c, c/2, … (halving while even, when
  // hierarchical), then 1. Going from size s to s', the corners of the
  // size-s' children of every active size-s sub-cell are sampled (each fine
  // vertex once); children of size s' > 1 are then kept when they pass the
  // band test with the band scaled by s'/c. The fine cells inside the
  // active sub-cells of the last size before 1 are meshed.
  std::vector<int> sizes = {c};
  while (sizes.back() > 1) {
    const int s = sizes.back();
    sizes.push_back(options.hierarchical && s % 2 == 0 ? s / 2 : 1);
  }
  LevelMask mask(c, c, num_active);
  for (int64_t a = 0; a < num_active; ++a) mask.Set(a, 0);
  // Brick index (z·(c+1) + y)·(c+1) + x -> (x, y, z).
  std::vector<std::array<uint8_t, 3>> brick_xyz(static_cast<size_t>(c + 1) * (c + 1) * (c + 1));
  for (size_t l = 0; l < brick_xyz.size(); ++l) {
    brick_xyz[l] = {static_cast<uint8_t>(l % (c + 1)), static_cast<uint8_t>(l / (c + 1) % (c + 1)),
                    static_cast<uint8_t>(l / ((c + 1) * (c + 1)))};
  }
  constexpr int64_t kCellGrain = 16;
  std::atomic<int64_t> fine_evals{0};
  double refine_select_ms = 0.0;
  timer.Reset();
  for (size_t level = 0; level + 1 < sizes.size(); ++level) {
    const int s2 = sizes[level + 1];
    // 3a. Mark the corners of the children as wanted: first in a bitmask
    // over the cell's (c+1)³ vertices (deduplicates shared corners), then in
    // the blocks. Bits are ORed in registers and stored once per word.
    const int stride = c + 1;
    auto mark_cell = [&](int64_t a, CellFrame& cell, std::vector<uint64_t>& want) {
      cell.Set(L, store, active_list[a]);
      std::fill(want.begin(), want.end(), 0);
      mask.ForEach(a, cell.ext, [&](const int(&lo)[3], const int(&hi)[3]) {
        // The x positions lo, lo + s2, …, hi as a bit pattern (c + 1 ≤ 17
        // bits), shifted into each row; a row spans at most two words.
        uint64_t pattern = 0;
        for (int x = lo[0];; x = std::min(x + s2, hi[0])) {
          pattern |= uint64_t{1} << x;
          if (x == hi[0]) break;
        }
        for (int z = lo[2];; z = std::min(z + s2, hi[2])) {
          for (int y = lo[1];; y = std::min(y + s2, hi[1])) {
            const int row = (z * stride + y) * stride;
            const int w0 = row / 64, sh = row % 64;
            want[w0] |= pattern << sh;
            if (sh > 0) want[w0 + 1] |= pattern >> (64 - sh);
            if (y == hi[1]) break;
          }
          if (z == hi[2]) break;
        }
      });
      int64_t dest = -1;
      uint64_t acc = 0;
      for (size_t w = 0; w < want.size(); ++w) {
        uint64_t m = want[w];
        while (m != 0) {
          const auto& p = brick_xyz[w * 64 + std::countr_zero(m)];
          m &= m - 1;
          int64_t slot, local;
          int q;
          cell.Locate(L, p[0], p[1], p[2], &slot, &local, &q);
          const int64_t word = (slot * 8 + q) * L.vwords + local / 64;
          if (word != dest) {
            if (dest >= 0) store.wanted[dest] |= acc;
            dest = word;
            acc = 0;
          }
          acc |= uint64_t{1} << (local % 64);
        }
      }
      if (dest >= 0) store.wanted[dest] |= acc;
    };
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, num_active, kCellGrain),
                      [&](const tbb::blocked_range<int64_t>& r) {
                        CellFrame cell;
                        std::vector<uint64_t> want((brick_xyz.size() + 63) / 64 + 1);
                        for (int64_t a = r.begin(); a < r.end(); ++a) mark_cell(a, cell, want);
                      });
    // 3b. Sample the wanted vertices, block by block. Chunks of consecutive
    // slots with at most `batch` wanted vertices each keep the batches full.
    // Word w of the vertices of slot s still to sample.
    auto wanted_word = [&](int64_t s, int w) {
      uint64_t m = 0;
      for (int q = 0; q < 8; ++q) m |= store.wanted[(s * 8 + q) * L.vwords + w];
      return m & ~store.sampled[s * L.vwords + w];
    };
    std::vector<int64_t> chunk_start = {0};
    {
      int64_t in_chunk = 0;
      for (int64_t s = 0; s < num_slots; ++s) {
        int64_t count = 0;
        for (int w = 0; w < L.vwords; ++w) count += std::popcount(wanted_word(s, w));
        if (in_chunk > 0 && in_chunk + count > batch) {
          chunk_start.push_back(s);
          in_chunk = 0;
        }
        in_chunk += count;
      }
      if (chunk_start.back() != num_slots) chunk_start.push_back(num_slots);
    }
    const int64_t num_chunks = static_cast<int64_t>(chunk_start.size()) - 1;
    tbb::parallel_for(
        tbb::blocked_range<int64_t>(0, num_chunks, 1), [&](const tbb::blocked_range<int64_t>& r) {
          std::vector<Vec3f> points;
          std::vector<int64_t> dest;
          std::vector<float> vals;
          for (int64_t chunk = r.begin(); chunk < r.end(); ++chunk) {
            points.clear();
            dest.clear();
            for (int64_t s = chunk_start[chunk]; s < chunk_start[chunk + 1]; ++s) {
              int64_t bx, by, bz;
              block_coords(s, &bx, &by, &bz);
              for (int w = 0; w < L.vwords; ++w) {
                uint64_t m = wanted_word(s, w);
                for (int q = 0; q < 8; ++q) store.wanted[(s * 8 + q) * L.vwords + w] = 0;
                store.sampled[s * L.vwords + w] |= m;
                while (m != 0) {
                  const int64_t local = int64_t{w} * 64 + std::countr_zero(m);
                  m &= m - 1;
                  const auto& l3 = L.xyz[local];
                  points.push_back(g.Vertex(bx * c + l3[0], by * c + l3[1], bz * c + l3[2]));
                  dest.push_back(s * L.c3 + local);
                }
              }
            }
            vals.resize(points.size());
            for (size_t lo = 0; lo < points.size(); lo += batch) {
              const size_t len = std::min(points.size() - lo, static_cast<size_t>(batch));
              fn(absl::MakeConstSpan(points.data() + lo, len),
                 absl::MakeSpan(vals.data() + lo, len));
            }
            for (size_t p = 0; p < points.size(); ++p) store.values[dest[p]] = vals[p];
            fine_evals.fetch_add(static_cast<int64_t>(points.size()), std::memory_order_relaxed);
          }
        });
    if (s2 == 1) break;
    // 3c. Keep the children that may hold the surface.
    Timer select_timer;
    const float band2 = band * static_cast<float>(s2) / static_cast<float>(c);
    LevelMask next(c, s2, num_active);
    tbb::parallel_for(
        tbb::blocked_range<int64_t>(0, num_active, kCellGrain),
        [&](const tbb::blocked_range<int64_t>& r) {
          CellFrame cell;
          for (int64_t a = r.begin(); a < r.end(); ++a) {
            cell.Set(L, store, active_list[a]);
            cell.LoadValues(L, store);
            mask.ForEach(a, cell.ext, [&](const int(&lo)[3], const int(&hi)[3]) {
              for (int z = lo[2]; z < hi[2]; z += s2) {
                for (int y = lo[1]; y < hi[1]; y += s2) {
                  for (int x = lo[0]; x < hi[0]; x += s2) {
                    const int x1 = std::min(x + s2, hi[0]);
                    const int y1 = std::min(y + s2, hi[1]);
                    const int z1 = std::min(z + s2, hi[2]);
                    float v[8];
                    for (int q = 0; q < 8; ++q) {
                      v[q] = cell.At(q & 1 ? x1 : x, q & 2 ? y1 : y, q & 4 ? z1 : z);
                    }
                    if (CellMayHoldSurface(v, iso, band2)) {
                      next.Set(a, ((z / s2) * next.per_axis + y / s2) * next.per_axis + x / s2);
                    }
                  }
                }
              }
            });
          }
        });
    mask = std::move(next);
    refine_select_ms += select_timer.ElapsedMs();
  }
  if (mask.size < c) {
    for (uint64_t w : mask.bits) st.active_refined_cells += std::popcount(w);
  }
  st.fine_evaluations = fine_evals.load();
  st.fine_eval_ms = timer.ElapsedMs() - refine_select_ms;
  st.select_ms += refine_select_ms;

  // 4. Marching cubes on the fine cells of the active sub-cells of `mask`.
  timer.Reset();
  const auto& table = MarchingCubesTable();
  const int W = L.ewords;
  store.edge_parts.assign(num_slots * 8 * W, 0);
  std::vector<int64_t> cell_triangles(num_active + 1, 0);
  // Case index of every fine cell of every active coarse cell, (z·c + y)·c + x;
  // 0 = no triangles (cases 0 and 255, unknown corners, cells not meshed).
  std::vector<uint8_t> cases(num_active * L.c3, 0);
  std::atomic<int64_t> fine_cells{0};
  // 4a. Classify; mark the edges the triangles use; count triangles. Per row
  // of the brick, bitmasks over x of the inside and unknown corners find the
  // fine cells with a sign change and no unknown corner without visiting
  // the others one by one.
  auto classify_cell = [&](int64_t a, CellFrame& cell, std::vector<uint32_t>& in_rows,
                           std::vector<uint32_t>& unknown_rows) {
    cell.Set(L, store, active_list[a]);
    cell.LoadValues(L, store);
    const int stride = c + 1;
    for (int z = 0; z <= cell.ext[2]; ++z) {
      for (int y = 0; y <= cell.ext[1]; ++y) {
        uint32_t in = 0, unknown = 0;
        for (int x = 0; x <= cell.ext[0]; ++x) {
          const float v = cell.At(x, y, z);
          in |= static_cast<uint32_t>(v < iso) << x;
          unknown |= static_cast<uint32_t>(!std::isfinite(v)) << x;
        }
        in_rows[z * stride + y] = in;
        unknown_rows[z * stride + y] = unknown;
      }
    }
    int64_t tris = 0, visited = 0;
    mask.ForEach(a, cell.ext, [&](const int(&lo)[3], const int(&hi)[3]) {
      const uint32_t x_range = ((uint32_t{1} << (hi[0] - lo[0])) - 1) << lo[0];
      for (int z = lo[2]; z < hi[2]; ++z) {
        for (int y = lo[1]; y < hi[1]; ++y) {
          visited += hi[0] - lo[0];
          const int r00 = z * stride + y, r10 = r00 + 1, r01 = r00 + stride, r11 = r01 + 1;
          const uint32_t any = in_rows[r00] | in_rows[r10] | in_rows[r01] | in_rows[r11];
          const uint32_t all = in_rows[r00] & in_rows[r10] & in_rows[r01] & in_rows[r11];
          const uint32_t unk =
              unknown_rows[r00] | unknown_rows[r10] | unknown_rows[r01] | unknown_rows[r11];
          // Bit x: fine cell [x, x + 1] has an inside corner / only inside
          // corners / an unknown corner.
          uint32_t mixed = (any | (any >> 1)) & ~(all & (all >> 1)) & ~(unk | (unk >> 1)) & x_range;
          while (mixed != 0) {
            const int x = std::countr_zero(mixed);
            mixed &= mixed - 1;
            int index;
            if (!cell.Case(x, y, z, iso, &index)) continue;
            const McCase& mc = table[index];
            if (mc.num_triangles == 0) continue;
            tris += mc.num_triangles;
            cases[a * L.c3 + L.Local(x, y, z)] = static_cast<uint8_t>(index);
            for (int e = 0; e < 12; ++e) {
              if (((mc.edge_mask >> e) & 1) == 0) continue;
              int64_t slot, bit;
              int q;
              cell.EdgeBit(L, x, y, z, e, &slot, &bit, &q);
              store.edge_parts[(slot * 8 + q) * W + (bit >> 6)] |= uint64_t{1} << (bit & 63);
            }
          }
        }
      }
    });
    cell_triangles[a] = tris;
    return visited;
  };
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, num_active, kCellGrain),
                    [&](const tbb::blocked_range<int64_t>& r) {
                      CellFrame cell;
                      const size_t rows = static_cast<size_t>(c + 1) * (c + 1);
                      std::vector<uint32_t> in_rows(rows), unknown_rows(rows);
                      int64_t visited = 0;
                      for (int64_t a = r.begin(); a < r.end(); ++a) {
                        visited += classify_cell(a, cell, in_rows, unknown_rows);
                      }
                      fine_cells.fetch_add(visited, std::memory_order_relaxed);
                    });
  st.fine_cells_visited = fine_cells.load();
  // 4b. Vertex numbers: prefix sums over edge-mask words in slot order.
  store.edges.assign(num_slots * W, 0);
  std::vector<uint32_t> word_base(num_slots * W + 1);
  int64_t num_vertices = 0;
  for (int64_t s = 0; s < num_slots; ++s) {
    for (int w = 0; w < W; ++w) {
      uint64_t m = 0;
      for (int q = 0; q < 8; ++q) m |= store.edge_parts[(s * 8 + q) * W + w];
      store.edges[s * W + w] = m;
      word_base[s * W + w] = static_cast<uint32_t>(num_vertices);
      num_vertices += std::popcount(m);
      if (num_vertices >= kNoVertex) return TooManyVertices(num_vertices);
    }
  }
  int64_t num_triangles = 0;
  for (int64_t a = 0; a < num_active; ++a) {
    const int64_t n = cell_triangles[a];
    cell_triangles[a] = num_triangles;
    num_triangles += n;
  }
  cell_triangles[num_active] = num_triangles;
  TriangleMesh mesh;
  mesh.vertices.resize(num_vertices);
  mesh.faces.resize(num_triangles);
  // 4c. Vertex positions.
  const int64_t axis_stride[3] = {1, c, int64_t{c} * c};
  tbb::parallel_for(
      tbb::blocked_range<int64_t>(0, num_slots, 64), [&](const tbb::blocked_range<int64_t>& r) {
        for (int64_t s = r.begin(); s < r.end(); ++s) {
          int64_t bx, by, bz;
          block_coords(s, &bx, &by, &bz);
          for (int w = 0; w < W; ++w) {
            uint64_t m = store.edges[s * W + w];
            uint32_t id = word_base[s * W + w];
            while (m != 0) {
              const int64_t bit = int64_t{w} * 64 + std::countr_zero(m);
              m &= m - 1;
              const int64_t local = bit / 3;
              const int axis = static_cast<int>(bit % 3);
              const auto& l3 = L.xyz[local];
              const int64_t i = bx * c + l3[0], j = by * c + l3[1], k = bz * c + l3[2];
              const float v0 = store.values[s * L.c3 + local];
              // The upper end is in the same block unless the edge leaves it.
              const float v1 = l3[axis] + 1 < c ? store.values[s * L.c3 + local + axis_stride[axis]]
                                                : store.ValueAt(L, i + (axis == 0), j + (axis == 1),
                                                                k + (axis == 2));
              mesh.vertices[id++] = EdgeVertex(g, i, j, k, axis, v0, v1, iso);
            }
          }
        }
      });
  // 4d. Triangles: by active coarse cell, then fine cell in z-, y-, x-major
  // order, then table order.
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, num_active, kCellGrain),
                    [&](const tbb::blocked_range<int64_t>& r) {
                      CellFrame cell;
                      for (int64_t a = r.begin(); a < r.end(); ++a) {
                        if (cell_triangles[a + 1] == cell_triangles[a]) continue;
                        cell.Set(L, store, active_list[a]);
                        int64_t out = cell_triangles[a];
                        const uint8_t* cell_cases = &cases[a * L.c3];
                        for (int64_t idx = 0; idx < L.c3; ++idx) {
                          if (cell_cases[idx] == 0) continue;
                          const int x = L.xyz[idx][0], y = L.xyz[idx][1], z = L.xyz[idx][2];
                          const McCase& mc = table[cell_cases[idx]];
                          uint32_t ids[12];
                          for (int e = 0; e < 12; ++e) {
                            if (((mc.edge_mask >> e) & 1) == 0) continue;
                            int64_t slot, bit;
                            cell.EdgeBit(L, x, y, z, e, &slot, &bit);
                            const int64_t w = slot * W + (bit >> 6);
                            const uint64_t below =
                                store.edges[w] & ((uint64_t{1} << (bit & 63)) - 1);
                            ids[e] = word_base[w] + static_cast<uint32_t>(std::popcount(below));
                          }
                          for (int t = 0; t < mc.num_triangles; ++t) {
                            const auto& tri = mc.triangles[t];
                            mesh.faces[out++] = {ids[tri[0]], ids[tri[1]], ids[tri[2]]};
                          }
                        }
                      }
                    });
  st.mc_ms = timer.ElapsedMs();

  if (options.compute_normals) AddFieldNormals(fn, g, options, &mesh, &st);
  st.field_evaluations = st.coarse_evaluations + st.fine_evaluations + st.normal_evaluations;
  st.vertices = num_vertices;
  st.triangles = num_triangles;
  st.total_ms = total.ElapsedMs();
  if (stats != nullptr) *stats = st;
  return mesh;
}

}  // namespace ngf::geometry
