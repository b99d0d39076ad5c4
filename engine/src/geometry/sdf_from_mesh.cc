#include "ngf/geometry/sdf_from_mesh.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "ngf/core/status.h"
#include "ngf/geometry/ray_caster.h"

namespace ngf::geometry {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

absl::Status ValidateOptions(const SdfOptions& o) {
  if (o.dim < 2 || o.dim > kMaxSdfDim) {
    return InvalidArgument("SDF dim = ", o.dim, " is outside [2, ", kMaxSdfDim, "]");
  }
  if (o.padding < 1 || 2 * o.padding >= o.dim) {
    return InvalidArgument("SDF padding = ", o.padding, " must be ≥ 1 and < dim/2 = ", o.dim / 2.0);
  }
  if (!(o.exact_band_cells >= 1.0 && o.exact_band_cells <= 1e3)) {
    return InvalidArgument("SDF exact_band_cells = ", o.exact_band_cells, " is outside [1, 1000]");
  }
  return absl::OkStatus();
}

std::vector<Vec3f> NodePositions(const SdfGrid& grid) {
  std::vector<Vec3f> p(grid.num_nodes());
  for (int k = 0; k < grid.dims.z(); ++k) {
    for (int j = 0; j < grid.dims.y(); ++j) {
      for (int i = 0; i < grid.dims.x(); ++i) {
        p[grid.Index(i, j, k)] = grid.NodePosition(i, j, k).cast<float>();
      }
    }
  }
  return p;
}

// A surface crossing on a grid row: distance from the row's ray start and
// whether the ray leaves the material there (back-facing hit).
struct Crossing {
  float t;
  bool leaving;
};

// Inside flags of every node from rays along grid axis `axis` travelling in
// direction `sign` (±1): a node is inside when the first crossing after it is
// a leaving one.
std::vector<uint8_t> InsideAlongAxis(const RayScene& scene, const SdfGrid& grid, int axis,
                                     int sign) {
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  const int n_axis = grid.dims[axis], n_u = grid.dims[u], n_v = grid.dims[v];
  const size_t rows = static_cast<size_t>(n_u) * n_v;
  Vec3f dir = Vec3f::Zero();
  dir[axis] = static_cast<float>(sign);
  const double length = (n_axis + 1) * grid.dx;
  std::vector<Vec3f> origins(rows);
  for (int b = 0; b < n_v; ++b) {
    for (int a = 0; a < n_u; ++a) {
      Vec3d o = grid.origin;
      o[u] += a * grid.dx;
      o[v] += b * grid.dx;
      o[axis] += sign > 0 ? -grid.dx : n_axis * grid.dx;
      origins[static_cast<size_t>(b) * n_u + a] = o.cast<float>();
    }
  }
  // March every row through all its crossings: one batch of rays per round.
  std::vector<std::vector<Crossing>> crossings(rows);
  std::vector<size_t> active(rows);
  for (size_t r = 0; r < rows; ++r) active[r] = r;
  std::vector<float> travelled(rows, 0.0f);
  const float eps = static_cast<float>(1e-4 * grid.dx);
  RayHits hits;
  for (int round = 0; round < 4096 && !active.empty(); ++round) {
    std::vector<Vec3f> o(active.size()), d(active.size(), dir);
    for (size_t q = 0; q < active.size(); ++q) o[q] = origins[active[q]];
    scene.CastRays(o, d, &hits, 0.0f, static_cast<float>(length));
    std::vector<size_t> next;
    for (size_t q = 0; q < active.size(); ++q) {
      if (!hits.hit(q)) continue;
      const size_t r = active[q];
      const float t = travelled[r] + hits.t[q];
      if (t > length) continue;
      crossings[r].push_back({t, hits.normal[q].dot(dir) > 0});
      const float step = hits.t[q] + eps;
      origins[r] += step * dir;
      travelled[r] += step;
      next.push_back(r);
    }
    active.swap(next);
  }
  std::vector<uint8_t> inside(grid.num_nodes(), 0);
  tbb::parallel_for(size_t{0}, rows, [&](size_t r) {
    const int a = static_cast<int>(r % n_u), b = static_cast<int>(r / n_u);
    const std::vector<Crossing>& c = crossings[r];
    size_t next = 0;
    for (int s = 0; s < n_axis; ++s) {  // nodes in travel order
      const int idx = sign > 0 ? s : n_axis - 1 - s;
      const float t = static_cast<float>((s + 1) * grid.dx);
      while (next < c.size() && c[next].t <= t) ++next;
      Vec3i ijk;
      ijk[axis] = idx;
      ijk[u] = a;
      ijk[v] = b;
      inside[grid.Index(ijk.x(), ijk.y(), ijk.z())] = next < c.size() && c[next].leaving;
    }
  });
  return inside;
}

// Fast sweeping of closest surface points from the nodes that have one to
// the rest (8 directions, `passes` times); `fixed` nodes keep theirs.
void SweepClosestPoints(const SdfGrid& grid, const std::vector<Vec3f>& nodes,
                        const std::vector<uint8_t>& fixed, std::vector<Vec3f>* closest,
                        std::vector<float>* dist, int passes) {
  const int nx = grid.dims.x(), ny = grid.dims.y(), nz = grid.dims.z();
  const size_t sx = 1, sy = static_cast<size_t>(nx), sz = static_cast<size_t>(nx) * ny;
  for (int pass = 0; pass < passes; ++pass) {
    for (int dir = 0; dir < 8; ++dir) {
      const int di = dir & 1 ? -1 : 1, dj = dir & 2 ? -1 : 1, dk = dir & 4 ? -1 : 1;
      for (int kk = 0; kk < nz; ++kk) {
        const int k = dk > 0 ? kk : nz - 1 - kk;
        for (int jj = 0; jj < ny; ++jj) {
          const int j = dj > 0 ? jj : ny - 1 - jj;
          for (int ii = 0; ii < nx; ++ii) {
            const int i = di > 0 ? ii : nx - 1 - ii;
            const size_t n = grid.Index(i, j, k);
            if (fixed[n]) continue;
            float best = (*dist)[n];
            auto consider = [&](size_t m) {
              if (!((*dist)[m] < kInf)) return;
              const float d = (nodes[n] - (*closest)[m]).norm();
              if (d < best) {
                best = d;
                (*closest)[n] = (*closest)[m];
              }
            };
            if (i - di >= 0 && i - di < nx) consider(di > 0 ? n - sx : n + sx);
            if (j - dj >= 0 && j - dj < ny) consider(dj > 0 ? n - sy : n + sy);
            if (k - dk >= 0 && k - dk < nz) consider(dk > 0 ? n - sz : n + sz);
            (*dist)[n] = best;
          }
        }
      }
    }
  }
}

absl::StatusOr<std::shared_ptr<const RayScene>> SceneOf(const TriangleMesh& mesh) {
  NGF_RETURN_IF_ERROR(mesh.Validate());
  if (mesh.faces.empty()) return InvalidArgument("SDF of a mesh without faces");
  return RayScene::FromMesh(std::make_shared<const TriangleMesh>(mesh));
}

}  // namespace

absl::StatusOr<SdfGrid> SdfGenGridFor(const TriangleMesh& mesh, const SdfOptions& options) {
  NGF_RETURN_IF_ERROR(ValidateOptions(options));
  if (mesh.vertices.empty()) return InvalidArgument("SDF grid of a mesh without vertices");
  Vec3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const Vec3f& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // SDFGen's float32 arithmetic (main.cpp of the dex-net fork).
  const float max_diff = (hi - lo).maxCoeff();
  if (!(max_diff > 0) || !std::isfinite(max_diff)) {
    return InvalidArgument("SDF grid: the mesh extent ", max_diff, " must be finite and > 0");
  }
  const float dx = max_diff / static_cast<float>(options.dim - 2 * options.padding);
  const Vec3f center = lo + (hi - lo) / 2.0f;
  const Vec3f origin = center - Vec3f::Constant((static_cast<float>(options.dim) * dx) / 2.0f);
  SdfGrid grid;
  grid.dims = Vec3i::Constant(options.dim);
  grid.dx = RoundToSdfText(dx);
  for (int a = 0; a < 3; ++a) grid.origin[a] = RoundToSdfText(origin[a]);
  return grid;
}

absl::StatusOr<SdfGrid> ComputeSdf(const TriangleMesh& mesh, const SdfOptions& options) {
  NGF_ASSIGN_OR_RETURN(SdfGrid grid, SdfGenGridFor(mesh, options));
  NGF_ASSIGN_OR_RETURN(const auto scene, SceneOf(mesh));
  const std::vector<Vec3f> nodes = NodePositions(grid);
  ClosestPoints exact;
  scene->ComputeClosestPoints(nodes, &exact,
                              static_cast<float>(options.exact_band_cells * grid.dx));
  std::vector<uint8_t> fixed(nodes.size());
  for (size_t n = 0; n < nodes.size(); ++n) fixed[n] = exact.distance[n] < kInf;
  SweepClosestPoints(grid, nodes, fixed, &exact.point, &exact.distance, 1);
  // Majority of three directions: a row grazing a vertex or an edge may miss a crossing.
  const std::vector<uint8_t> in_x = InsideAlongAxis(*scene, grid, 0, +1);
  const std::vector<uint8_t> in_y = InsideAlongAxis(*scene, grid, 1, +1);
  const std::vector<uint8_t> in_z = InsideAlongAxis(*scene, grid, 2, +1);
  std::vector<uint8_t> inside(nodes.size());
  for (size_t n = 0; n < nodes.size(); ++n) inside[n] = in_x[n] + in_y[n] + in_z[n] >= 2;
  grid.values.resize(nodes.size());
  // A node no sweep reached (impossible on a connected grid) keeps SDFGen's
  // initial upper bound, (nx + ny + nz)·dx.
  const float far = static_cast<float>((grid.dims.sum()) * grid.dx);
  tbb::parallel_for(size_t{0}, nodes.size(), [&](size_t n) {
    const float d = exact.distance[n] < kInf ? exact.distance[n] : far;
    grid.values[n] = RoundToSdfText(inside[n] ? -d : d);
  });
  return grid;
}

std::vector<std::string> SdfMeshCheck::Problems() const {
  std::vector<std::string> out;
  if (!grid_matches) out.push_back("grid: " + grid_mismatch);
  if (sign_checked > 0 && sign_mismatches * 200 > sign_checked) {
    out.push_back(absl::StrFormat("signs: %d of %d nodes off the surface disagree with the mesh",
                                  sign_mismatches, sign_checked));
  }
  if (near_checked > 0 && max_near_error > 0.25 * dx) {
    out.push_back(absl::StrFormat("values: |sdf| near the surface is off by up to %.3g (dx %.3g)",
                                  max_near_error, dx));
  }
  return out;
}

absl::StatusOr<SdfMeshCheck> CheckSdfAgainstMesh(const SdfGrid& grid, const TriangleMesh& mesh,
                                                 const SdfOptions& options) {
  NGF_RETURN_IF_ERROR(grid.Validate());
  NGF_ASSIGN_OR_RETURN(const SdfGrid expected, SdfGenGridFor(mesh, options));
  NGF_ASSIGN_OR_RETURN(const auto scene, SceneOf(mesh));
  SdfMeshCheck check;
  check.dx = grid.dx;
  const double tol = 2e-5 * expected.dx * options.dim;  // 6-digit rounding of the header
  if (grid.dims != expected.dims) {
    check.grid_mismatch =
        absl::StrFormat("dims %dx%dx%d, SDFGen gives %dx%dx%d", grid.dims.x(), grid.dims.y(),
                        grid.dims.z(), expected.dims.x(), expected.dims.y(), expected.dims.z());
  } else if (std::fabs(grid.dx - expected.dx) > 1e-5 * expected.dx) {
    check.grid_mismatch = absl::StrFormat("dx %.6g, SDFGen gives %.6g", grid.dx, expected.dx);
  } else if ((grid.origin - expected.origin).cwiseAbs().maxCoeff() > tol) {
    check.grid_mismatch =
        absl::StrFormat("origin (%.6g, %.6g, %.6g), SDFGen gives (%.6g, %.6g, %.6g)",
                        grid.origin.x(), grid.origin.y(), grid.origin.z(), expected.origin.x(),
                        expected.origin.y(), expected.origin.z());
  }
  check.grid_matches = check.grid_mismatch.empty();

  const std::vector<Vec3f> nodes = NodePositions(grid);
  const std::vector<uint8_t> inside = InsideAlongAxis(*scene, grid, 2, -1);
  std::vector<Vec3f> near;
  std::vector<double> near_value;
  for (size_t n = 0; n < nodes.size(); ++n) {
    const double v = grid.values[n];
    if (std::fabs(v) > 1.5 * grid.dx) {
      ++check.sign_checked;
      check.sign_mismatches += (v < 0) != (inside[n] != 0);
    } else if (std::fabs(v) < grid.dx) {
      near.push_back(nodes[n]);
      near_value.push_back(std::fabs(v));
    }
  }
  ClosestPoints exact;
  scene->ComputeClosestPoints(near, &exact, static_cast<float>(4 * grid.dx));
  check.near_checked = near.size();
  for (size_t q = 0; q < near.size(); ++q) {
    const double d = exact.distance[q] < kInf ? exact.distance[q] : 4 * grid.dx;
    check.max_near_error = std::max(check.max_near_error, std::fabs(d - near_value[q]));
  }
  return check;
}

}  // namespace ngf::geometry
