// `ngf bench mc`: the mapper's mesh refresh on the GraspNet workspace
// (x, y ∈ [−0.5, 0.55], z ∈ [−0.01, 0.34], 5 mm voxels = 210 × 210 × 70
// cells). The field is an analytic stand-in for the NGF TSDF: tanh(d/τ),
// τ = 0.04 m, where d is the distance to a table-top plane and 10
// spheres and boxes resting on it. Reports the near-surface extractor
// (default options) against the dense reference: wall-clock times, field
// evaluations and triangles. It checks that both give the same mesh.
//
// The analytic field is far cheaper per sample than the NGF's MLP. So the
// benchmark also prints the refresh time expected with the real field: the
// field module measures about 10–15 M samples/s of inference on 2 cores.
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/geometry/marching_cubes.h"

namespace ngf::bench {
namespace {

using geometry::MarchingCubesStats;

constexpr float kTau = 0.04f;
constexpr float kVoxel = 0.005f;

struct Sphere {
  Vec3f c;
  float r;
};
struct Box {
  Vec3f c, half;
};

// Ten objects on the table (z = 0), 3–16 cm tall.
const std::array<Sphere, 5> kSpheres = {{{{0.12f, 0.15f, 0.05f}, 0.05f},
                                         {{-0.21f, 0.07f, 0.035f}, 0.035f},
                                         {{0.02f, -0.18f, 0.06f}, 0.06f},
                                         {{0.31f, -0.05f, 0.04f}, 0.04f},
                                         {{-0.05f, 0.31f, 0.03f}, 0.03f}}};
const std::array<Box, 5> kBoxes = {{{{-0.25f, -0.22f, 0.08f}, {0.04f, 0.06f, 0.08f}},
                                    {{0.22f, 0.28f, 0.03f}, {0.07f, 0.04f, 0.03f}},
                                    {{-0.02f, 0.05f, 0.05f}, {0.05f, 0.05f, 0.05f}},
                                    {{0.33f, -0.3f, 0.025f}, {0.03f, 0.09f, 0.025f}},
                                    {{-0.36f, 0.2f, 0.06f}, {0.025f, 0.025f, 0.06f}}}};

float SceneSdf(const Vec3f& p) {
  float d = p.z();
  for (const Sphere& s : kSpheres) d = std::min(d, (p - s.c).norm() - s.r);
  for (const Box& b : kBoxes) {
    const Vec3f q = (p - b.c).cwiseAbs() - b.half;
    d = std::min(d, q.cwiseMax(0.0f).norm() + std::min(q.maxCoeff(), 0.0f));
  }
  return d;
}

void SceneTsdf(absl::Span<const Vec3f> points, absl::Span<float> values) {
  for (size_t i = 0; i < points.size(); ++i) values[i] = std::tanh(SceneSdf(points[i]) / kTau);
}

// Triangles as position triples, rotated so the smallest position is first,
// and sorted: equal for meshes that differ only in vertex and face order.
std::vector<std::array<std::array<float, 3>, 3>> Canonical(const TriangleMesh& m) {
  std::vector<std::array<std::array<float, 3>, 3>> out;
  out.reserve(m.faces.size());
  for (const Triangle& f : m.faces) {
    std::array<std::array<float, 3>, 3> t;
    for (int k = 0; k < 3; ++k) {
      const Vec3f& v = m.vertices[f[k]];
      t[k] = {v.x(), v.y(), v.z()};
    }
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    out.push_back(t);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

absl::Status RunMarchingCubesBench(const BenchOptions& options, std::ostream& out) {
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<size_t>(threads));
  const Bounds3f bounds(Vec3f(-0.5f, -0.5f, -0.01f), Vec3f(0.55f, 0.55f, 0.34f));
  const geometry::ScalarFieldFn field = SceneTsdf;
  const geometry::NearSurfaceOptions near_options;  // defaults: factor 4, band ≈ 0.76
  const geometry::MarchingCubesOptions dense_options;
  out << "mc: threads=" << threads << (options.quick ? " (quick)" : "") << ", GraspNet bounds at "
      << kVoxel * 1e3 << " mm, tanh(d/" << kTau << ") of a table plane + 5 spheres + 5 boxes"
      << std::endl;

  // Warm-up (TBB workers, first touches), and the equality check.
  MarchingCubesStats ns, ds;
  NGF_ASSIGN_OR_RETURN(TriangleMesh near, geometry::MarchingCubesNearSurface(field, bounds, kVoxel,
                                                                             near_options, &ns));
  NGF_ASSIGN_OR_RETURN(TriangleMesh dense,
                       geometry::MarchingCubesDense(field, bounds, kVoxel, dense_options, &ds));
  if (near.vertices.size() != dense.vertices.size() || Canonical(near) != Canonical(dense)) {
    return Internal("mc: near-surface mesh (", near.vertices.size(), " vertices, ",
                    near.faces.size(), " faces) differs from the dense reference (",
                    dense.vertices.size(), " vertices, ", dense.faces.size(), " faces)");
  }

  // Interleaved repetitions; medians of the per-stage times.
  const int rounds = options.quick ? 3 : 8;
  const int near_per_round = 3;
  std::vector<double> near_ms, dense_ms, coarse_ms, select_ms, fine_ms, mc_ms;
  double near_cpu_s = 0.0;
  for (int r = 0; r < rounds; ++r) {
    for (int k = 0; k < near_per_round; ++k) {
      const double cpu0 = ProcessCpuSeconds();
      Timer t;
      NGF_ASSIGN_OR_RETURN(
          near, geometry::MarchingCubesNearSurface(field, bounds, kVoxel, near_options, &ns));
      near_ms.push_back(t.ElapsedMs());
      near_cpu_s += ProcessCpuSeconds() - cpu0;
      coarse_ms.push_back(ns.coarse_eval_ms);
      select_ms.push_back(ns.select_ms);
      fine_ms.push_back(ns.fine_eval_ms);
      mc_ms.push_back(ns.mc_ms);
    }
    Timer t;
    NGF_ASSIGN_OR_RETURN(dense,
                         geometry::MarchingCubesDense(field, bounds, kVoxel, dense_options, &ds));
    dense_ms.push_back(t.ElapsedMs());
  }
  const double near_t = Median(near_ms), dense_t = Median(dense_ms);
  const double near_cpu_ms = near_cpu_s * 1e3 / near_ms.size();
  // The analytic field's own throughput (same threads, batches of 8192), to
  // split the near-surface time into field time and extraction overhead.
  double field_rate = 0.0;
  {
    constexpr int64_t kPoints = 1 << 21, kBatch = 8192;
    std::vector<Vec3f> pts(kPoints);
    for (int64_t i = 0; i < kPoints; ++i) {
      pts[i] = Vec3f(-0.5f + 1.05f * static_cast<float>(i % 211) / 211.0f,
                     -0.5f + 1.05f * static_cast<float>(i / 211 % 211) / 211.0f,
                     -0.01f + 0.35f * static_cast<float>(i % 71) / 71.0f);
    }
    std::vector<float> vals(kPoints);
    std::vector<double> rates;
    for (int rep = 0; rep < 3; ++rep) {
      Timer t;
      tbb::parallel_for(tbb::blocked_range<int64_t>(0, kPoints / kBatch, 1),
                        [&](const tbb::blocked_range<int64_t>& r) {
                          for (int64_t b = r.begin(); b < r.end(); ++b) {
                            field(absl::MakeConstSpan(pts.data() + b * kBatch, kBatch),
                                  absl::MakeSpan(vals.data() + b * kBatch, kBatch));
                          }
                        });
      rates.push_back(kPoints / t.ElapsedSeconds());
    }
    field_rate = Median(rates);
  }
  const double field_ms = ns.field_evaluations / field_rate * 1e3;
  const double mc_overhead = std::max(0.0, near_t - field_ms);
  geometry::NearSurfaceOptions two_level = near_options;
  two_level.hierarchical = false;
  MarchingCubesStats ts;
  NGF_ASSIGN_OR_RETURN(TriangleMesh two_level_mesh,
                       geometry::MarchingCubesNearSurface(field, bounds, kVoxel, two_level, &ts));
  if (two_level_mesh.faces.size() != near.faces.size()) {
    return Internal("mc: the two-level near-surface mesh has ", two_level_mesh.faces.size(),
                    " faces, the hierarchical one ", near.faces.size());
  }

  out << "mc: grid " << ns.cells.x() << " x " << ns.cells.y() << " x " << ns.cells.z()
      << " cells; coarse factor " << near_options.coarse_factor << ", band " << Fixed(ns.band, 3)
      << "; active coarse cells " << ns.active_coarse_cells << " of " << ns.coarse_cells << " ("
      << Fixed(100.0 * ns.active_coarse_cells / ns.coarse_cells, 1) << " %), refined cells kept "
      << ns.active_refined_cells << ", fine cells meshed " << ns.fine_cells_visited << std::endl;
  out << "mc: near-surface " << Fixed(near_t, 2) << " ms (median of " << near_ms.size()
      << "): coarse eval " << Fixed(Median(coarse_ms), 2) << ", select "
      << Fixed(Median(select_ms), 2) << ", fine eval " << Fixed(Median(fine_ms), 2) << ", mc "
      << Fixed(Median(mc_ms), 2) << " ms; " << Fixed(near_cpu_ms, 2) << " cpu-ms per call; evals "
      << ns.field_evaluations << " (" << ns.coarse_evaluations << " coarse + "
      << ns.fine_evaluations << " fine); without hierarchical refinement " << ts.field_evaluations
      << " evals" << std::endl;
  out << "mc: dense " << Fixed(dense_t, 2) << " ms (median of " << dense_ms.size() << "): eval "
      << Fixed(ds.fine_eval_ms, 2) << ", mc " << Fixed(ds.mc_ms, 2) << " ms; evals "
      << ds.field_evaluations << "; near-surface uses "
      << Fixed(100.0 * ns.field_evaluations / ds.field_evaluations, 2) << " % of them" << std::endl;
  out << "mc: mesh " << near.vertices.size() << " vertices, " << near.faces.size()
      << " triangles; near-surface == dense (same triangles, bit-identical positions)" << std::endl;
  // Estimate with the MLP field (not a RESULT): the extraction overhead
  // (near-surface time minus the analytic field's share) plus field samples at
  // 10–15 M/s.
  auto est = [&](int64_t evals, double rate_per_s, double overhead_ms) {
    return static_cast<double>(evals) / rate_per_s * 1e3 + overhead_ms;
  };
  const double dense_overhead = std::max(0.0, dense_t - ds.field_evaluations / field_rate * 1e3);
  out << "mc: analytic field " << Fixed(field_rate * 1e-6, 1) << " M samples/s ("
      << Fixed(field_ms, 1) << " ms of the near-surface time); extraction overhead "
      << Fixed(mc_overhead, 1) << " ms" << std::endl;
  out << "mc: estimate with the NGF MLP at 10-15 M samples/s: near-surface "
      << Fixed(est(ns.field_evaluations, 15e6, mc_overhead), 1) << "-"
      << Fixed(est(ns.field_evaluations, 10e6, mc_overhead), 1) << " ms, dense "
      << Fixed(est(ds.field_evaluations, 15e6, dense_overhead), 0) << "-"
      << Fixed(est(ds.field_evaluations, 10e6, dense_overhead), 0) << " ms" << std::endl;

  PrintResult(out, "mc",
              {{"near_surface_ms", Fixed(near_t, 2)},
               {"dense_ms", Fixed(dense_t, 2)},
               {"evals", std::to_string(ns.field_evaluations)},
               {"dense_evals", std::to_string(ds.field_evaluations)},
               {"triangles", std::to_string(near.faces.size())},
               {"threads", std::to_string(threads)},
               {"vertices", std::to_string(near.vertices.size())},
               {"active_coarse_cells", std::to_string(ns.active_coarse_cells)},
               {"near_surface_cpu_ms", Fixed(near_cpu_ms, 2)}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
