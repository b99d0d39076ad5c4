#include "ngf/geometry/marching_cubes.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "ngf/geometry/mesh_ops.h"

namespace ngf::geometry {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kTau = 0.04f;  // TSDF truncation of the field, metres

// The GraspNet workspace used by the mapper.
Bounds3f GraspNetBounds() {
  return Bounds3f(Vec3f(-0.5f, -0.5f, -0.01f), Vec3f(0.55f, 0.55f, 0.34f));
}

using PointFn = std::function<float(const Vec3f&)>;

// A batch callback from a per-point function; counts the points it is given.
ScalarFieldFn Field(PointFn f, std::atomic<int64_t>* counter = nullptr) {
  return [f = std::move(f), counter](absl::Span<const Vec3f> p, absl::Span<float> v) {
    if (counter != nullptr) counter->fetch_add(static_cast<int64_t>(p.size()));
    for (size_t i = 0; i < p.size(); ++i) v[i] = f(p[i]);
  };
}

float SphereSdf(const Vec3f& p, const Vec3f& c, float r) { return (p - c).norm() - r; }
float BoxSdf(const Vec3f& p, const Vec3f& c, const Vec3f& half) {
  const Vec3f q = (p - c).cwiseAbs() - half;
  return q.cwiseMax(0.0f).norm() + std::min(q.maxCoeff(), 0.0f);
}
PointFn Tanh(PointFn sdf) {
  return [sdf = std::move(sdf)](const Vec3f& p) { return std::tanh(sdf(p) / kTau); };
}

const Vec3f kSphereCenter(0.0213f, -0.0347f, 0.1611f);
constexpr float kSphereRadius = 0.15f;
float Sphere(const Vec3f& p) { return SphereSdf(p, kSphereCenter, kSphereRadius); }

// Table-top-like union: a plane, spheres and boxes (not an exact SDF, but
// 1-Lipschitz).
float Union(const Vec3f& p) {
  float d = p.z() - 0.0013f;  // table top
  d = std::min(d, SphereSdf(p, Vec3f(0.1f, 0.12f, 0.06f), 0.06f));
  d = std::min(d, SphereSdf(p, Vec3f(-0.2f, 0.05f, 0.04f), 0.045f));
  d = std::min(d, BoxSdf(p, Vec3f(0.25f, -0.2f, 0.05f), Vec3f(0.05f, 0.08f, 0.05f)));
  d = std::min(d, BoxSdf(p, Vec3f(-0.1f, -0.25f, 0.1f), Vec3f(0.03f, 0.03f, 0.1f)));
  return d;
}

// A 3 mm plate (thinner than a voxel).
float ThinPlate(const Vec3f& p) {
  return BoxSdf(p, Vec3f(0.01f, 0.02f, 0.1204f), Vec3f(0.3f, 0.25f, 0.0015f));
}

// ---------------------------------------------------------------------------
// Mesh checks.

using Pos = std::array<float, 3>;
using Tri = std::array<Pos, 3>;

Pos P(const Vec3f& v) { return {v.x(), v.y(), v.z()}; }

// Triangles as position triples, each rotated (keeping orientation) so that
// the smallest position comes first, sorted.
std::vector<Tri> CanonicalTriangles(const TriangleMesh& m) {
  std::vector<Tri> out;
  out.reserve(m.faces.size());
  for (const Triangle& f : m.faces) {
    Tri t = {P(m.vertices[f[0]]), P(m.vertices[f[1]]), P(m.vertices[f[2]])};
    const int first = static_cast<int>(std::min_element(t.begin(), t.end()) - t.begin());
    std::rotate(t.begin(), t.begin() + first, t.end());
    out.push_back(t);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<Pos> SortedVertices(const TriangleMesh& m) {
  std::vector<Pos> out;
  for (const Vec3f& v : m.vertices) out.push_back(P(v));
  std::sort(out.begin(), out.end());
  return out;
}

// The same mesh up to vertex and face order, with bit-identical positions.
::testing::AssertionResult SameMesh(const TriangleMesh& a, const TriangleMesh& b) {
  if (a.vertices.size() != b.vertices.size() || a.faces.size() != b.faces.size()) {
    return ::testing::AssertionFailure()
           << "sizes differ: " << a.vertices.size() << " vs " << b.vertices.size() << " vertices, "
           << a.faces.size() << " vs " << b.faces.size() << " faces";
  }
  if (SortedVertices(a) != SortedVertices(b)) {
    return ::testing::AssertionFailure() << "vertex positions differ";
  }
  const std::vector<Tri> ta = CanonicalTriangles(a), tb = CanonicalTriangles(b);
  for (size_t i = 0; i < ta.size(); ++i) {
    if (ta[i] != tb[i]) return ::testing::AssertionFailure() << "triangle " << i << " differs";
  }
  return ::testing::AssertionSuccess();
}

struct EdgeReport {
  int64_t edges = 0;
  int64_t bad_count = 0;        // undirected edges not in exactly two faces
  int64_t bad_orientation = 0;  // edges not used once in each direction
};

EdgeReport CheckEdges(const TriangleMesh& m) {
  std::unordered_map<uint64_t, int> directed;
  for (const Triangle& f : m.faces) {
    for (int e = 0; e < 3; ++e) {
      const uint64_t a = f[e], b = f[(e + 1) % 3];
      ++directed[(a << 32) | b];
    }
  }
  EdgeReport r;
  for (const auto& [key, n] : directed) {
    const uint64_t a = key >> 32, b = key & 0xffffffffu;
    const auto it = directed.find((b << 32) | a);
    const int back = it == directed.end() ? 0 : it->second;
    if (a < b || back == 0) ++r.edges;
    if (a > b && back != 0) continue;  // counted with its reverse
    if (n + back != 2) ++r.bad_count;
    if (n != 1 || back != 1) ++r.bad_orientation;
  }
  return r;
}

void ExpectClosedOriented(const TriangleMesh& m, const std::string& what) {
  const EdgeReport r = CheckEdges(m);
  EXPECT_GT(m.faces.size(), 0u) << what;
  EXPECT_EQ(r.bad_count, 0) << what << ": edges not shared by exactly two triangles";
  EXPECT_EQ(r.bad_orientation, 0) << what << ": inconsistently oriented edges";
  EXPECT_GT(EnclosedVolume(m), 0.0) << what;
}

// ---------------------------------------------------------------------------
// Table.

TEST(MarchingCubesTableTest, CasesUseExactlyTheCrossedEdges) {
  const auto& table = MarchingCubesTable();
  EXPECT_EQ(table[0].num_triangles, 0);
  EXPECT_EQ(table[255].num_triangles, 0);
  int max_triangles = 0;
  for (int c = 0; c < 256; ++c) {
    const McCase& mc = table[c];
    uint16_t crossed = 0;
    for (int e = 0; e < 12; ++e) {
      const bool a = (c >> kMcEdgeCorners[e][0]) & 1, b = (c >> kMcEdgeCorners[e][1]) & 1;
      if (a != b) crossed |= static_cast<uint16_t>(1u << e);
    }
    EXPECT_EQ(mc.edge_mask, crossed) << "case " << c;
    uint16_t used = 0;
    for (int t = 0; t < mc.num_triangles; ++t) {
      const auto& tri = mc.triangles[t];
      EXPECT_TRUE(tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2]) << "case " << c;
      for (uint8_t e : tri) used |= static_cast<uint16_t>(1u << e);
    }
    EXPECT_EQ(used, crossed) << "case " << c;
    EXPECT_EQ(mc.num_triangles > 0, crossed != 0) << "case " << c;
    max_triangles = std::max<int>(max_triangles, mc.num_triangles);
  }
  EXPECT_EQ(max_triangles, 5);
  // A single inside corner: one triangle facing away from it.
  EXPECT_EQ(table[1].num_triangles, 1);
}

// Random values on a grid, outside (+1) on the grid boundary, so every
// surface is closed: the mesh must be closed and consistently oriented for
// every mix of cases, with values exactly at iso too.
TEST(MarchingCubesTableTest, RandomFieldsGiveClosedOrientedMeshes) {
  constexpr int kN = 14;
  const Bounds3f bounds(Vec3f::Zero(), Vec3f::Constant(1.0f));
  const float voxel = 1.0f / kN;
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    const bool with_zeros = seed % 2 == 0;
    auto f = [seed, with_zeros, voxel](const Vec3f& p) {
      const int i = static_cast<int>(std::lround(p.x() / voxel));
      const int j = static_cast<int>(std::lround(p.y() / voxel));
      const int k = static_cast<int>(std::lround(p.z() / voxel));
      if (i <= 0 || j <= 0 || k <= 0 || i >= kN || j >= kN || k >= kN) return 1.0f;
      uint32_t h = seed * 0x9E3779B9u ^ (i * 73856093u) ^ (j * 19349663u) ^ (k * 83492791u);
      h ^= h >> 15;
      h *= 0x2c1b3c6du;
      h ^= h >> 12;
      const float u = static_cast<float>(h % 1000) / 999.0f * 2.0f - 1.0f;
      return with_zeros ? std::round(u * 1.4f) / 1.4f : u;  // some exact zeros
    };
    auto dense = MarchingCubesDense(Field(f), bounds, voxel, 0.0f);
    ASSERT_TRUE(dense.ok()) << dense.status();
    ExpectClosedOriented(*dense, "seed " + std::to_string(seed));
    // Near-surface with every cell active must give the same mesh.
    for (int factor : {1, 3, 4}) {
      NearSurfaceOptions o;
      o.coarse_factor = factor;
      o.band = std::numeric_limits<float>::infinity();
      auto near = MarchingCubesNearSurface(Field(f), bounds, voxel, o);
      ASSERT_TRUE(near.ok()) << near.status();
      EXPECT_TRUE(SameMesh(*dense, *near)) << "seed " << seed << " factor " << factor;
    }
  }
}

// ---------------------------------------------------------------------------
// Dense reference on an exact sphere.

void ExpectSphere(const TriangleMesh& m, float voxel, const std::string& what) {
  ASSERT_GT(m.vertices.size(), 1000u) << what;
  float worst = 0.0f;
  for (const Vec3f& v : m.vertices) {
    worst = std::max(worst, std::abs((v - kSphereCenter).norm() - kSphereRadius));
  }
  EXPECT_LT(worst, 0.1f * voxel) << what;
  ExpectClosedOriented(m, what);
  const EdgeReport r = CheckEdges(m);
  const int64_t euler =
      static_cast<int64_t>(m.vertices.size()) - r.edges + static_cast<int64_t>(m.faces.size());
  EXPECT_EQ(euler, 2) << what << ": not a genus-0 surface";
  const double volume = EnclosedVolume(m);
  const double exact = 4.0 / 3.0 * std::numbers::pi * std::pow(kSphereRadius, 3);
  EXPECT_NEAR(volume / exact, 1.0, 0.02) << what;
  // Every face's normal points away from the centre.
  int64_t inward = 0;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const Vec3f n = FaceNormal(m, f);
    const Vec3f c =
        (m.vertices[m.faces[f][0]] + m.vertices[m.faces[f][1]] + m.vertices[m.faces[f][2]]) / 3.0f;
    inward += n.dot(c - kSphereCenter) < 0.0f;
  }
  EXPECT_EQ(inward, 0) << what;
}

TEST(MarchingCubesDenseTest, SphereIsAccurateWatertightAndOutward) {
  const float voxel = 0.005f;
  MarchingCubesStats stats;
  auto mesh =
      MarchingCubesDense(Field(Sphere), GraspNetBounds(), voxel, MarchingCubesOptions{}, &stats);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ExpectSphere(*mesh, voxel, "dense");
  EXPECT_EQ(stats.cells, Vec3i(210, 210, 70));
  EXPECT_EQ(stats.field_evaluations, int64_t{211} * 211 * 71);
  EXPECT_EQ(stats.vertices, static_cast<int64_t>(mesh->vertices.size()));
  EXPECT_EQ(stats.triangles, static_cast<int64_t>(mesh->faces.size()));
  EXPECT_TRUE(mesh->Validate().ok());
  EXPECT_FALSE(mesh->has_normals());
}

TEST(MarchingCubesDenseTest, IsoShiftsTheSurface) {
  const float voxel = 0.005f;
  auto mesh = MarchingCubesDense(Field(Sphere), GraspNetBounds(), voxel, 0.02f);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  for (const Vec3f& v : mesh->vertices) {
    ASSERT_NEAR((v - kSphereCenter).norm(), kSphereRadius + 0.02f, 0.1f * voxel);
  }
}

TEST(MarchingCubesDenseTest, FieldNormalsPointOutward) {
  MarchingCubesOptions o;
  o.compute_normals = true;
  MarchingCubesStats stats;
  auto mesh = MarchingCubesDense(Field(Sphere), GraspNetBounds(), 0.005f, o, &stats);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->normals.size(), mesh->vertices.size());
  for (size_t i = 0; i < mesh->vertices.size(); ++i) {
    const Vec3f radial = (mesh->vertices[i] - kSphereCenter).normalized();
    ASSERT_GT(mesh->normals[i].dot(radial), 0.999f) << "vertex " << i;
  }
  EXPECT_EQ(stats.normal_evaluations, 6 * static_cast<int64_t>(mesh->vertices.size()));
}

// ---------------------------------------------------------------------------
// Near-surface == dense.

struct Case {
  std::string name;
  PointFn f;
  Bounds3f bounds;
  float voxel;
  NearSurfaceOptions options;
};

NearSurfaceOptions WithBand(float band, int factor = 4) {
  NearSurfaceOptions o;
  o.band = band;
  o.coarse_factor = factor;
  return o;
}
NearSurfaceOptions MetricSdf(int factor = 4) {
  // An SDF in metres is 1-Lipschitz.
  NearSurfaceOptions o;
  o.coarse_factor = factor;
  o.lipschitz_per_m = 1.0f;
  o.band_safety = 1.01f;
  return o;
}

TEST(MarchingCubesNearSurfaceTest, EqualsDenseOnAnalyticFields) {
  const Bounds3f gn = GraspNetBounds();
  // Sizes that are not multiples of the coarse cell: partial coarse cells.
  const Bounds3f odd(Vec3f(-0.151f, -0.133f, -0.011f), Vec3f(0.163f, 0.147f, 0.219f));
  const PointFn box = [](const Vec3f& p) {
    return BoxSdf(p, Vec3f(0.003f, -0.011f, 0.1f), Vec3f(0.1f, 0.07f, 0.06f));
  };
  const PointFn small_sphere = [](const Vec3f& p) {
    return SphereSdf(p, Vec3f(0.01f, 0.02f, 0.09f), 0.08f);
  };
  std::vector<Case> cases = {
      {"sphere", Sphere, gn, 0.005f, MetricSdf()},
      {"box", box, gn, 0.005f, MetricSdf()},
      {"union", Union, gn, 0.005f, MetricSdf()},
      {"thin plate", ThinPlate, gn, 0.005f, MetricSdf()},
      {"tanh union (default band)", Tanh(Union), gn, 0.005f, NearSurfaceOptions{}},
      {"tanh sphere (default band)", Tanh(Sphere), gn, 0.005f, NearSurfaceOptions{}},
      {"tanh box, odd bounds", Tanh(box), odd, 0.004f, NearSurfaceOptions{}},
      {"tanh union, odd bounds, factor 3", Tanh(Union), odd, 0.004f,
       [] {
         NearSurfaceOptions o;
         o.coarse_factor = 3;
         return o;
       }()},
      {"sphere, odd bounds, factor 2", small_sphere, odd, 0.004f, MetricSdf(2)},
      {"sphere, odd bounds, factor 5", small_sphere, odd, 0.004f, MetricSdf(5)},
      {"sphere, odd bounds, factor 8", small_sphere, odd, 0.004f, MetricSdf(8)},
      {"sphere, odd bounds, factor 6", small_sphere, odd, 0.004f, MetricSdf(6)},
      {"sphere, odd bounds, factor 16", small_sphere, odd, 0.004f, MetricSdf(16)},
      {"sphere, factor 1", small_sphere, odd, 0.004f, MetricSdf(1)},
      {"tanh plate, iso 0.2", Tanh(ThinPlate), gn, 0.005f,
       [] {
         NearSurfaceOptions o;
         o.iso = 0.2f;
         return o;
       }()},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    MarchingCubesOptions dense_options;
    dense_options.iso = c.options.iso;
    MarchingCubesStats ds;
    auto dense = MarchingCubesDense(Field(c.f), c.bounds, c.voxel, dense_options, &ds);
    ASSERT_TRUE(dense.ok()) << dense.status();
    EXPECT_GT(dense->faces.size(), 100u);
    int64_t evals[2] = {0, 0};
    for (bool hierarchical : {false, true}) {
      SCOPED_TRACE(hierarchical ? "hierarchical" : "two-level");
      NearSurfaceOptions o = c.options;
      o.hierarchical = hierarchical;
      MarchingCubesStats ns;
      auto near = MarchingCubesNearSurface(Field(c.f), c.bounds, c.voxel, o, &ns);
      ASSERT_TRUE(near.ok()) << near.status();
      EXPECT_TRUE(SameMesh(*dense, *near));
      if (o.coarse_factor > 1) {
        EXPECT_LT(ns.field_evaluations, ds.field_evaluations);
      } else {  // the coarse grid is the fine grid
        EXPECT_EQ(ns.field_evaluations, ds.field_evaluations);
        EXPECT_EQ(ns.fine_evaluations, 0);
      }
      EXPECT_EQ(ns.vertices, static_cast<int64_t>(near->vertices.size()));
      EXPECT_EQ(ns.triangles, static_cast<int64_t>(near->faces.size()));
      EXPECT_TRUE(near->Validate().ok());
      evals[hierarchical] = ns.field_evaluations;
    }
    EXPECT_LE(evals[1], evals[0]);
  }
}

TEST(MarchingCubesNearSurfaceTest, SphereIsAccurateWatertightAndOutward) {
  auto mesh = MarchingCubesNearSurface(Field(Sphere), GraspNetBounds(), 0.005f, MetricSdf());
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ExpectSphere(*mesh, 0.005f, "near-surface");
}

TEST(MarchingCubesNearSurfaceTest, FewFieldEvaluationsOnASphere) {
  std::atomic<int64_t> dense_calls{0}, near_calls{0};
  MarchingCubesStats ds, ns;
  auto dense = MarchingCubesDense(Field(Tanh(Sphere), &dense_calls), GraspNetBounds(), 0.005f,
                                  MarchingCubesOptions{}, &ds);
  auto near = MarchingCubesNearSurface(Field(Tanh(Sphere), &near_calls), GraspNetBounds(), 0.005f,
                                       NearSurfaceOptions{}, &ns);
  ASSERT_TRUE(dense.ok() && near.ok());
  EXPECT_TRUE(SameMesh(*dense, *near));
  EXPECT_EQ(ds.field_evaluations, dense_calls.load());
  EXPECT_EQ(ns.field_evaluations, near_calls.load());
  EXPECT_EQ(ns.field_evaluations, ns.coarse_evaluations + ns.fine_evaluations);
  EXPECT_LT(static_cast<double>(ns.field_evaluations), 0.15 * ds.field_evaluations)
      << ns.field_evaluations << " vs " << ds.field_evaluations;
  EXPECT_NEAR(ns.band, 1.75f * 25.0f * 0.02f * std::sqrt(3.0f) / 2.0f, 1e-4f);
  EXPECT_EQ(ns.coarse_cells, int64_t{53} * 53 * 18);
  EXPECT_GT(ns.active_coarse_cells, 0);
  EXPECT_LT(ns.active_coarse_cells, ns.coarse_cells / 4);
  EXPECT_EQ(ns.fine_cells_visited > 0, true);
}

TEST(MarchingCubesNearSurfaceTest, NormalsEqualDense) {
  NearSurfaceOptions no;
  no.compute_normals = true;
  MarchingCubesOptions dopt;
  dopt.compute_normals = true;
  auto dense = MarchingCubesDense(Field(Tanh(Union)), GraspNetBounds(), 0.005f, dopt);
  auto near = MarchingCubesNearSurface(Field(Tanh(Union)), GraspNetBounds(), 0.005f, no);
  ASSERT_TRUE(dense.ok() && near.ok());
  ASSERT_TRUE(SameMesh(*dense, *near));
  std::map<Pos, Vec3f> by_position;
  for (size_t i = 0; i < dense->vertices.size(); ++i) {
    by_position[P(dense->vertices[i])] = dense->normals[i];
  }
  for (size_t i = 0; i < near->vertices.size(); ++i) {
    ASSERT_EQ(by_position.at(P(near->vertices[i])), near->normals[i]) << "vertex " << i;
    ASSERT_NEAR(near->normals[i].norm(), 1.0f, 1e-5f);
  }
}

TEST(MarchingCubesNearSurfaceTest, BatchesRespectBatchSize) {
  std::atomic<int64_t> calls{0}, largest{0}, empty{0};
  const ScalarFieldFn f = [&](absl::Span<const Vec3f> p, absl::Span<float> v) {
    calls.fetch_add(1);
    if (p.empty() || p.size() != v.size()) empty.fetch_add(1);
    int64_t seen = largest.load();
    while (static_cast<int64_t>(p.size()) > seen &&
           !largest.compare_exchange_weak(seen, p.size())) {
    }
    for (size_t i = 0; i < p.size(); ++i) v[i] = Tanh(Union)(p[i]);
  };
  NearSurfaceOptions o;
  o.batch_size = 1000;
  o.compute_normals = true;
  MarchingCubesStats st;
  auto near = MarchingCubesNearSurface(f, GraspNetBounds(), 0.005f, o, &st);
  ASSERT_TRUE(near.ok());
  EXPECT_LE(largest.load(), 1000);
  EXPECT_EQ(empty.load(), 0);
  // Batches are nearly full: few more calls than evaluations / batch size.
  EXPECT_LT(calls.load(), st.field_evaluations / 1000 + 40);
  MarchingCubesOptions d;
  d.batch_size = 1000;
  d.compute_normals = true;
  auto dense = MarchingCubesDense(f, GraspNetBounds(), 0.005f, d);
  ASSERT_TRUE(dense.ok());
  EXPECT_TRUE(SameMesh(*dense, *near));
  EXPECT_LE(largest.load(), 1000);
}

// A band that is too small for the field misses a sphere hidden inside one
// coarse cell, and the safe band finds it: the equality test can fail.
TEST(MarchingCubesNearSurfaceTest, UnsafeBandMissesSurfaceSafeBandFindsIt) {
  const Bounds3f bounds(Vec3f::Zero(), Vec3f::Constant(0.2f));
  // Centre of the coarse cell [0.04, 0.06]³ (voxel 5 mm × 4).
  const PointFn tiny = [](const Vec3f& p) {
    return SphereSdf(p, Vec3f::Constant(0.0503f), 0.0042f);
  };
  auto dense = MarchingCubesDense(Field(tiny), bounds, 0.005f, 0.0f);
  ASSERT_TRUE(dense.ok());
  ASSERT_GT(dense->faces.size(), 0u);
  auto unsafe = MarchingCubesNearSurface(Field(tiny), bounds, 0.005f, WithBand(0.0f));
  ASSERT_TRUE(unsafe.ok());
  EXPECT_EQ(unsafe->faces.size(), 0u);
  EXPECT_FALSE(SameMesh(*dense, *unsafe));
  auto safe = MarchingCubesNearSurface(Field(tiny), bounds, 0.005f, MetricSdf());
  ASSERT_TRUE(safe.ok());
  EXPECT_TRUE(SameMesh(*dense, *safe));
}

TEST(MarchingCubesNearSurfaceTest, OutputDoesNotDependOnThreadCount) {
  auto run = [](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    auto m = MarchingCubesNearSurface(Field(Tanh(Union)), GraspNetBounds(), 0.005f);
    EXPECT_TRUE(m.ok());
    return *std::move(m);
  };
  const TriangleMesh one = run(1);
  for (int threads : {2, 4}) {
    const TriangleMesh many = run(threads);
    ASSERT_EQ(one.vertices.size(), many.vertices.size());
    ASSERT_EQ(one.faces.size(), many.faces.size());
    for (size_t i = 0; i < one.vertices.size(); ++i) {
      ASSERT_EQ(P(one.vertices[i]), P(many.vertices[i])) << "vertex " << i;
    }
    for (size_t i = 0; i < one.faces.size(); ++i) {
      ASSERT_EQ(one.faces[i], many.faces[i]) << "face " << i;
    }
  }
}

// ---------------------------------------------------------------------------
// Unknown (NaN) values.

TEST(MarchingCubesNanTest, NanRegionsProduceNoTriangles) {
  constexpr float kCut = 0.05f;
  const PointFn cut = [](const Vec3f& p) { return p.x() > kCut ? kNan : Tanh(Sphere)(p); };
  auto dense = MarchingCubesDense(Field(cut), GraspNetBounds(), 0.005f, 0.0f);
  auto near = MarchingCubesNearSurface(Field(cut), GraspNetBounds(), 0.005f);
  ASSERT_TRUE(dense.ok() && near.ok());
  ASSERT_GT(dense->faces.size(), 1000u);
  for (const Vec3f& v : dense->vertices) ASSERT_LE(v.x(), kCut);
  EXPECT_TRUE(SameMesh(*dense, *near));
  // The mesh is open along the unknown region.
  EXPECT_GT(CheckEdges(*dense).bad_count, 0);

  // Fully unknown: empty mesh, no fine samples.
  MarchingCubesStats ns;
  auto none = MarchingCubesNearSurface(Field([](const Vec3f&) { return kNan; }), GraspNetBounds(),
                                       0.005f, NearSurfaceOptions{}, &ns);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->faces.size(), 0u);
  EXPECT_EQ(none->vertices.size(), 0u);
  EXPECT_EQ(ns.active_coarse_cells, 0);
  EXPECT_EQ(ns.fine_evaluations, 0);
  auto none_dense =
      MarchingCubesDense(Field([](const Vec3f&) { return kNan; }), GraspNetBounds(), 0.005f);
  ASSERT_TRUE(none_dense.ok());
  EXPECT_EQ(none_dense->faces.size(), 0u);
}

TEST(MarchingCubesNanTest, ScatteredNanCellsAreSkipped) {
  // Every vertex whose hashed index is 0 mod 7 is unknown.
  const float voxel = 0.005f;
  const PointFn holes = [voxel](const Vec3f& p) {
    const int64_t i = std::lround((p.x() + 0.5f) / voxel), j = std::lround((p.y() + 0.5f) / voxel),
                  k = std::lround((p.z() + 0.01f) / voxel);
    if ((i * 31 + j * 17 + k * 7) % 7 == 0) return kNan;
    return Tanh(Sphere)(p);
  };
  auto dense = MarchingCubesDense(Field(holes), GraspNetBounds(), voxel, 0.0f);
  auto near = MarchingCubesNearSurface(Field(holes), GraspNetBounds(), voxel);
  ASSERT_TRUE(dense.ok() && near.ok());
  EXPECT_GT(dense->faces.size(), 0u);
  EXPECT_TRUE(SameMesh(*dense, *near));
}

// ---------------------------------------------------------------------------
// Bad input.

void ExpectInvalid(const absl::Status& s, const std::vector<std::string>& needles) {
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  for (const std::string& n : needles) {
    EXPECT_NE(s.message().find(n), absl::string_view::npos) << "'" << n << "' not in: " << s;
  }
}

TEST(MarchingCubesInputTest, BadInputsAreClearErrors) {
  const ScalarFieldFn f = Field(Sphere);
  const Bounds3f gn = GraspNetBounds();
  for (bool near : {false, true}) {
    SCOPED_TRACE(near ? "near-surface" : "dense");
    auto run = [&](const ScalarFieldFn& fn, const Bounds3f& b, float voxel,
                   NearSurfaceOptions o = {}) {
      return near ? MarchingCubesNearSurface(fn, b, voxel, o).status()
                  : MarchingCubesDense(fn, b, voxel, static_cast<const MarchingCubesOptions&>(o))
                        .status();
    };
    ExpectInvalid(run(f, gn, 0.0f), {"voxel_size_m", "0"});
    ExpectInvalid(run(f, gn, -1.0f), {"voxel_size_m", "-1"});
    ExpectInvalid(run(f, gn, kNan), {"voxel_size_m", "nan"});
    ExpectInvalid(run(f, Bounds3f(), 0.005f), {"bounds axis 0"});
    ExpectInvalid(run(f, Bounds3f(Vec3f(0, 0, 1), Vec3f(1, 1, 0)), 0.005f),
                  {"bounds axis 2", "min=1", "max=0"});
    ExpectInvalid(run(f, Bounds3f(Vec3f::Zero(), Vec3f::Ones()), 1e-4f),
                  {"exceeds the limit", "1000000000", "voxel_size_m=0.0001"});
    ExpectInvalid(run(ScalarFieldFn(), gn, 0.005f), {"callback"});
    NearSurfaceOptions bad_iso;
    bad_iso.iso = kNan;
    ExpectInvalid(run(f, gn, 0.005f, bad_iso), {"iso", "nan"});
    NearSurfaceOptions bad_batch;
    bad_batch.batch_size = 0;
    ExpectInvalid(run(f, gn, 0.005f, bad_batch), {"batch_size", "0"});
  }
  for (int factor : {0, 17}) {
    NearSurfaceOptions o;
    o.coarse_factor = factor;
    ExpectInvalid(MarchingCubesNearSurface(f, gn, 0.005f, o).status(),
                  {"coarse_factor", std::to_string(factor)});
  }
  ExpectInvalid(MarchingCubesNearSurface(f, gn, 0.005f, WithBand(-0.5f)).status(),
                {"band", "-0.5"});
  ExpectInvalid(MarchingCubesNearSurface(f, gn, 0.005f, WithBand(kNan)).status(), {"band", "nan"});
  // A grid just under the limit is accepted by the grid builder.
  auto g = MakeMarchingCubesGrid(Bounds3f(Vec3f::Zero(), Vec3f(1.0f, 1.0f, 0.5f)), 0.001f);
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->cells, Vec3i(1000, 1000, 500));
  EXPECT_EQ(g->num_vertices(), int64_t{1001} * 1001 * 501);
}

TEST(MarchingCubesInputTest, GridCoversBoundsWithoutSpareLayer) {
  auto g = MakeMarchingCubesGrid(GraspNetBounds(), 0.005f);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->cells, Vec3i(210, 210, 70));
  auto h = MakeMarchingCubesGrid(Bounds3f(Vec3f::Zero(), Vec3f(0.0101f, 0.001f, 1.0f)), 0.005f);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->cells, Vec3i(3, 1, 200));
  EXPECT_FLOAT_EQ(g->Vertex(210, 0, 70).x(), 0.55f);
  EXPECT_NEAR(g->Vertex(210, 0, 70).z(), 0.34f, 1e-6f);
}

TEST(MarchingCubesInputTest, SafeBand) {
  EXPECT_NEAR(NearSurfaceSafeBand(25.0f, 0.005f, 4), 0.4330127f, 1e-6f);
  EXPECT_NEAR(NearSurfaceSafeBand(1.0f, 0.01f, 2), 0.0173205f, 1e-6f);
}

}  // namespace
}  // namespace ngf::geometry
