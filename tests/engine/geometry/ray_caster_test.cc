#include "ngf/geometry/ray_caster.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/reference/ray_casts.h"

namespace ngf::geometry {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// A closed sphere with random radial bumps (irregular triangles, no symmetry).
std::shared_ptr<const TriangleMesh> BumpySphere(float radius, int rings, int segments,
                                                uint64_t seed, Vec3f center = Vec3f::Zero()) {
  TriangleMesh m = MakeSphere(center, radius, rings, segments);
  Rng rng(seed);
  for (Vec3f& v : m.vertices) {
    v = center + (v - center) * static_cast<float>(1.0 + 0.08 * (rng.Uniform() - 0.5));
  }
  return std::make_shared<const TriangleMesh>(std::move(m));
}

std::shared_ptr<const MeshShape> ShapeOf(std::shared_ptr<const TriangleMesh> mesh) {
  auto shape = MeshShape::Create(std::move(mesh));
  EXPECT_TRUE(shape.ok()) << shape.status();
  return *shape;
}

SE3 RandomPose(Rng* rng, double spread) {
  const Vec3d axis = Vec3d(rng->Normal(), rng->Normal(), rng->Normal()).normalized();
  return SE3(Quatd(Eigen::AngleAxisd(rng->Uniform(0, 6.28), axis)),
             Vec3d(rng->Uniform(-spread, spread), rng->Uniform(-spread, spread),
                   rng->Uniform(-spread, spread)));
}

// Three posed instances of two shapes (one shape instanced twice), ids 7, 3, 7.
std::vector<RayScene::Instance> PosedInstances() {
  auto sphere = ShapeOf(BumpySphere(0.5f, 10, 20, 1));
  auto box = ShapeOf(std::make_shared<const TriangleMesh>(
      MakeBox(Vec3f(-0.3f, -0.2f, -0.4f), Vec3f(0.3f, 0.2f, 0.4f))));
  Rng rng(11);
  std::vector<RayScene::Instance> inst(3);
  inst[0] = {sphere, RandomPose(&rng, 0.6), 7};
  inst[1] = {box, RandomPose(&rng, 0.6), 3};
  inst[2] = {sphere, RandomPose(&rng, 0.6), 7};
  return inst;
}

std::shared_ptr<const RayScene> BuildOrDie(std::vector<RayScene::Instance> instances) {
  auto scene = RayScene::Build(std::move(instances));
  EXPECT_TRUE(scene.ok()) << scene.status();
  return *scene;
}

struct Rays {
  std::vector<Vec3f> origins, directions;
};

// Origins in a cube of half-size `extent`, aimed near the origin, with
// non-unit direction lengths (t is in units of |d|).
Rays RandomRays(size_t n, float extent, uint64_t seed) {
  Rng rng(seed);
  Rays r;
  for (size_t i = 0; i < n; ++i) {
    const Vec3f o(rng.Uniform(-extent, extent), rng.Uniform(-extent, extent),
                  rng.Uniform(-extent, extent));
    const Vec3f target(rng.Uniform(-0.8, 0.8), rng.Uniform(-0.8, 0.8), rng.Uniform(-0.8, 0.8));
    r.origins.push_back(o);
    r.directions.push_back((target - o).normalized() * static_cast<float>(rng.Uniform(0.5, 2.0)));
  }
  return r;
}

// The world-frame meshes of a scene, for brute-force references.
std::vector<TriangleMesh> WorldMeshes(const RayScene& scene) {
  std::vector<TriangleMesh> out;
  for (const auto& in : scene.instances()) out.push_back(Transformed(in.shape->mesh(), in.T_W_O));
  return out;
}

void ExpectSameHits(const RayHits& a, const RayHits& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  int mismatches = 0;
  for (size_t i = 0; i < a.size() && mismatches < 10; ++i) {
    const bool same =
        a.geometry_id[i] == b.geometry_id[i] && a.primitive_id[i] == b.primitive_id[i] &&
        (a.hit(i) ? std::abs(a.t[i] - b.t[i]) <= 1e-5f * std::max(1.0f, a.t[i])
                  : a.t[i] == kInf && b.t[i] == kInf) &&
        (a.normal[i] - b.normal[i]).norm() < 1e-5f && (a.uv[i] - b.uv[i]).norm() < 1e-5f;
    if (!same) {
      ++mismatches;
      ADD_FAILURE() << what << ": ray " << i << " geometry " << a.geometry_id[i] << " vs "
                    << b.geometry_id[i] << ", primitive " << a.primitive_id[i] << " vs "
                    << b.primitive_id[i] << ", t " << a.t[i] << " vs " << b.t[i];
    }
  }
}

TEST(RayCasterTest, CastRaysMatchesReferenceAndBruteForceOnOneMesh) {
  auto mesh = BumpySphere(0.7f, 16, 32, 3);
  auto scene_or = RayScene::FromMesh(mesh);
  ASSERT_TRUE(scene_or.ok()) << scene_or.status();
  const RayScene& scene = **scene_or;
  EXPECT_EQ(scene.num_triangles(), mesh->num_faces());
  EXPECT_EQ(scene.bounds().min, mesh->Bounds().min);
  EXPECT_EQ(scene.bounds().max, mesh->Bounds().max);

  const Rays rays = RandomRays(20000, 2.0f, 5);
  RayHits fast, ref;
  scene.CastRays(rays.origins, rays.directions, &fast);
  reference::CastRaysReference(scene, rays.origins, rays.directions, &ref);
  ExpectSameHits(fast, ref, "CastRays vs CastRaysReference");

  int hits = 0, disagreements = 0;
  for (size_t i = 0; i < fast.size(); ++i) {
    reference::BruteForceHit bf;
    const bool bf_hit =
        reference::BruteForceIntersect(*mesh, rays.origins[i], rays.directions[i], 0.0f, kInf, &bf);
    if (bf_hit != fast.hit(i) || (bf_hit && bf.primitive_id != fast.primitive_id[i])) {
      // Only edge and silhouette grazing rays may disagree.
      ++disagreements;
      if (bf_hit && fast.hit(i)) {
        EXPECT_NEAR(bf.t, fast.t[i], 1e-5f) << "ray " << i;
      }
      continue;
    }
    if (!bf_hit) continue;
    ++hits;
    EXPECT_EQ(fast.geometry_id[i], 0u);
    EXPECT_NEAR(fast.t[i], bf.t, 1e-5f * std::max(1.0f, bf.t)) << "ray " << i;
    EXPECT_LT((fast.uv[i] - bf.uv).norm(), 1e-4f) << "ray " << i;
    EXPECT_LT((fast.normal[i] - FaceNormal(*mesh, fast.primitive_id[i])).norm(), 1e-5f)
        << "ray " << i;
  }
  EXPECT_GT(hits, 5000);
  EXPECT_LE(disagreements, 3);
}

TEST(RayCasterTest, CastRaysMatchesReferenceAndBruteForceOnInstances) {
  auto scene = BuildOrDie(PosedInstances());
  const std::vector<TriangleMesh> world = WorldMeshes(*scene);
  const Rays rays = RandomRays(10000, 2.5f, 9);
  RayHits fast, ref;
  scene->CastRays(rays.origins, rays.directions, &fast);
  reference::CastRaysReference(*scene, rays.origins, rays.directions, &ref);
  ExpectSameHits(fast, ref, "instanced CastRays vs CastRaysReference");

  int hits = 0, disagreements = 0;
  for (size_t i = 0; i < fast.size(); ++i) {
    float best_t = kInf;
    size_t best_inst = 0;
    reference::BruteForceHit best{};
    for (size_t k = 0; k < world.size(); ++k) {
      reference::BruteForceHit h;
      if (reference::BruteForceIntersect(world[k], rays.origins[i], rays.directions[i], 0, kInf,
                                         &h) &&
          h.t < best_t) {
        best_t = h.t;
        best = h;
        best_inst = k;
      }
    }
    const bool bf_hit = best_t < kInf;
    if (bf_hit != fast.hit(i) || (bf_hit && best.primitive_id != fast.primitive_id[i])) {
      ++disagreements;
      continue;
    }
    if (!bf_hit) continue;
    ++hits;
    EXPECT_EQ(fast.geometry_id[i], scene->instances()[best_inst].geometry_id) << "ray " << i;
    EXPECT_NEAR(fast.t[i], best.t, 1e-5f * std::max(1.0f, best.t)) << "ray " << i;
    // Normals are rotated into the world frame.
    EXPECT_LT((fast.normal[i] - FaceNormal(world[best_inst], best.primitive_id)).norm(), 1e-5f)
        << "ray " << i;
  }
  EXPECT_GT(hits, 2000);
  EXPECT_LE(disagreements, 3);
}

TEST(RayCasterTest, CastCameraMatchesReferenceForAnyImageSize) {
  auto scene = BuildOrDie(PosedInstances());
  const SE3 T_W_C = LookAt(Vec3d(2.2, -1.5, 1.1), Vec3d(0, 0, 0));
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{
           {64, 48}, {77, 45}, {203, 131}, {13, 9}, {1, 1}, {9, 1}, {1, 17}}) {
    CameraIntrinsics in{w, h, 0.9 * w, 0.9 * w, (w - 1) / 2.0 + 0.3, (h - 1) / 2.0 - 0.2};
    RayHits fast, ref, per_ray;
    // Sentinels: Resize keeps them, so every pixel must be overwritten by a tile.
    fast.Resize(static_cast<size_t>(w) * h);
    std::fill(fast.t.begin(), fast.t.end(), -1.0f);
    std::fill(fast.primitive_id.begin(), fast.primitive_id.end(), 12345u);
    scene->CastCamera(in, T_W_C, &fast);
    reference::CastCameraReference(*scene, in, T_W_C, &ref);
    reference::CastCameraPerRayParallel(*scene, in, T_W_C, &per_ray);
    ASSERT_EQ(fast.size(), static_cast<size_t>(w * h));
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    ExpectSameHits(fast, ref, "CastCamera vs reference " + size);
    ExpectSameHits(per_ray, ref, "CastCameraPerRayParallel vs reference " + size);
    if (w == 77) {
      int hits = 0;
      for (size_t i = 0; i < fast.size(); ++i) hits += fast.hit(i);
      EXPECT_GT(hits, w * h / 10);
      EXPECT_LT(hits, w * h);
    }
  }
}

TEST(RayCasterTest, CameraRaysEqualCastRaysOfTheSameRays) {
  auto scene = BuildOrDie(PosedInstances());
  const SE3 T_W_C = LookAt(Vec3d(-1.8, 1.9, 0.7), Vec3d(0.1, 0, 0));
  const CameraIntrinsics in{41, 23, 30.0, 31.0, 20.2, 11.7};
  RayHits cam, rays_hits;
  scene->CastCamera(in, T_W_C, &cam);
  std::vector<Vec3f> o, d;
  for (int v = 0; v < in.height; ++v) {
    for (int u = 0; u < in.width; ++u) {
      o.push_back(T_W_C.t().cast<float>());
      d.push_back(T_W_C.Rotate(in.RayDirection(u, v)).cast<float>());
    }
  }
  scene->CastRays(o, d, &rays_hits);
  int same = 0;
  for (size_t i = 0; i < cam.size(); ++i) {
    same += cam.geometry_id[i] == rays_hits.geometry_id[i] &&
            cam.primitive_id[i] == rays_hits.primitive_id[i];
    if (cam.hit(i) && rays_hits.hit(i)) {
      EXPECT_NEAR(cam.t[i], rays_hits.t[i], 1e-5f);
    }
  }
  // Ray directions may differ in the last bit, so edge rays may pick a neighbour.
  EXPECT_GE(same, static_cast<int>(cam.size()) - 3);
}

TEST(RayCasterTest, CameraDepthOfPlanesIsAnalytic) {
  const SE3 T_W_C =
      SE3(Quatd(Eigen::AngleAxisd(0.6, Vec3d(0.3, 1, -0.2).normalized())), Vec3d(0.5, -0.3, 1.2));
  const CameraIntrinsics in{75, 53, 60.0, 62.0, 36.4, 27.1};
  const double d = 1.7;
  for (const Vec3d& n_C : {Vec3d(0, 0, 1), Vec3d(0.2, -0.3, 1).normalized()}) {
    // A large quad through (0, 0, d) (camera frame) with normal n_C, facing the camera.
    const Vec3d a = n_C.unitOrthogonal(), b = n_C.cross(a);
    const Vec3d c(0, 0, d);
    auto plane = std::make_shared<TriangleMesh>();
    for (const Vec3d& p : std::vector<Vec3d>{c - 5 * a - 5 * b, c + 5 * a - 5 * b,
                                             c + 5 * a + 5 * b, c - 5 * a + 5 * b}) {
      plane->vertices.push_back((T_W_C * p).cast<float>());
    }
    // Winding so that the normal faces the camera (−n_C).
    plane->faces = {{0, 2, 1}, {0, 3, 2}};
    auto scene = RayScene::FromMesh(plane);
    ASSERT_TRUE(scene.ok()) << scene.status();
    RayHits hits;
    (*scene)->CastCamera(in, T_W_C, &hits);
    const Vec3f expected_normal = T_W_C.Rotate(-n_C).cast<float>();
    for (int v = 0; v < in.height; ++v) {
      for (int u = 0; u < in.width; ++u) {
        const size_t i = static_cast<size_t>(v) * in.width + u;
        ASSERT_TRUE(hits.hit(i)) << u << "," << v;
        const Vec3d r = in.RayDirection(u, v);
        const double z = n_C.dot(c) / n_C.dot(r);  // z-depth of the plane along this ray
        EXPECT_NEAR(hits.t[i], z, 2e-6 * z) << u << "," << v;
        EXPECT_LT((hits.normal[i] - expected_normal).norm(), 1e-5f);
      }
    }
    // t_near / t_far clip the plane.
    (*scene)->CastCamera(in, T_W_C, &hits, 0.0f, 1.0f);
    for (size_t i = 0; i < hits.size(); ++i) EXPECT_FALSE(hits.hit(i));
  }
}

TEST(RayCasterTest, InstancedBoxNormalsAreRotatedFaceNormals) {
  auto box_mesh = std::make_shared<const TriangleMesh>(
      MakeBox(Vec3f(-0.5f, -0.25f, -0.1f), Vec3f(0.5f, 0.25f, 0.1f)));
  auto box = ShapeOf(box_mesh);
  const SE3 T_W_O(Quatd(Eigen::AngleAxisd(1.1, Vec3d(0.2, 0.5, 1).normalized())),
                  Vec3d(1, 2, -0.5));
  // Two instances so that the instance path is used; the second is far away.
  auto scene = BuildOrDie({{box, T_W_O, 42}, {box, SE3::Translation(Vec3d(50, 0, 0)), 9}});
  const Vec3f half(0.5f, 0.25f, 0.1f);
  std::vector<Vec3f> o, d;
  std::vector<Vec3f> expected_n;
  std::vector<float> expected_t;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      Vec3f n_O = Vec3f::Zero();
      n_O[axis] = static_cast<float>(sign);
      // From 1 m outside the face centre (slightly off-centre), straight at it.
      const Vec3f p_O = n_O * (half[axis] + 1.0f) +
                        Vec3f(0.013f, -0.021f, 0.007f).cwiseProduct(Vec3f::Ones() - n_O.cwiseAbs());
      o.push_back((T_W_O * p_O.cast<double>()).cast<float>());
      d.push_back(T_W_O.Rotate(-n_O.cast<double>()).cast<float>());
      expected_n.push_back(T_W_O.Rotate(n_O.cast<double>()).cast<float>());
      expected_t.push_back(1.0f);
    }
  }
  RayHits hits, ref;
  scene->CastRays(o, d, &hits);
  reference::CastRaysReference(*scene, o, d, &ref);
  ExpectSameHits(hits, ref, "box rays");
  for (size_t i = 0; i < o.size(); ++i) {
    ASSERT_TRUE(hits.hit(i)) << "ray " << i;
    EXPECT_EQ(hits.geometry_id[i], 42u);
    EXPECT_NEAR(hits.t[i], expected_t[i], 1e-5f);
    EXPECT_LT((hits.normal[i] - expected_n[i]).norm(), 1e-5f) << "ray " << i;
    EXPECT_NEAR(hits.normal[i].norm(), 1.0f, 1e-6f);
    // The hit triangle is one of the two of the face the normal names.
    EXPECT_LT((FaceNormal(*box_mesh, hits.primitive_id[i]) -
               T_W_O.inverse().Rotate(hits.normal[i].cast<double>()).cast<float>())
                  .norm(),
              1e-5f);
  }
}

TEST(RayCasterTest, OcclusionAgreesWithIntersection) {
  auto scene = BuildOrDie(PosedInstances());
  const Rays rays = RandomRays(5000, 2.5f, 21);
  for (float t_far : {kInf, 1.2f}) {
    RayHits hits;
    std::vector<uint8_t> occ;
    scene->CastRays(rays.origins, rays.directions, &hits, 0.0f, t_far);
    scene->Occluded(rays.origins, rays.directions, &occ, 0.0f, t_far);
    ASSERT_EQ(occ.size(), hits.size());
    int n_occ = 0, mismatches = 0;
    for (size_t i = 0; i < occ.size(); ++i) {
      n_occ += occ[i];
      mismatches += (occ[i] != 0) != hits.hit(i);
    }
    EXPECT_GT(n_occ, 500);
    EXPECT_EQ(mismatches, 0) << "t_far " << t_far;
  }
}

// Independent closest point on a triangle (double): the plane projection when
// it falls inside, otherwise the nearest point on the three edges.
Vec3d BruteClosestOnTriangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  auto on_segment = [&p](const Vec3d& s, const Vec3d& e) {
    const Vec3d se = e - s;
    const double t = std::clamp((p - s).dot(se) / se.squaredNorm(), 0.0, 1.0);
    return Vec3d(s + t * se);
  };
  const Vec3d n = (b - a).cross(c - a);
  const Vec3d q = p - n * (n.dot(p - a) / n.squaredNorm());
  const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                      (a - c).cross(q - c).dot(n) >= 0;
  if (inside) return q;
  Vec3d best = on_segment(a, b);
  for (const Vec3d& e : {on_segment(b, c), on_segment(c, a)}) {
    if ((e - p).norm() < (best - p).norm()) best = e;
  }
  return best;
}

double BruteClosestDistance(const std::vector<TriangleMesh>& world, const Vec3f& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const TriangleMesh& m : world) {
    for (const Triangle& f : m.faces) {
      const Vec3d q =
          BruteClosestOnTriangle(p.cast<double>(), m.vertices[f[0]].cast<double>(),
                                 m.vertices[f[1]].cast<double>(), m.vertices[f[2]].cast<double>());
      best = std::min(best, (q - p.cast<double>()).norm());
    }
  }
  return best;
}

void CheckClosestPoints(const RayScene& scene, const std::vector<Vec3f>& points) {
  const std::vector<TriangleMesh> world = WorldMeshes(scene);
  ClosestPoints cp;
  scene.ComputeClosestPoints(points, &cp);
  ASSERT_EQ(cp.distance.size(), points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const double expected = BruteClosestDistance(world, points[i]);
    EXPECT_NEAR(cp.distance[i], expected, 1e-5) << "point " << i;
    EXPECT_NEAR((cp.point[i] - points[i]).norm(), cp.distance[i], 1e-5) << "point " << i;
    // The reported point lies on the reported triangle of the reported instance.
    bool on_triangle = false;
    for (size_t k = 0; k < world.size(); ++k) {
      if (scene.instances()[k].geometry_id != cp.geometry_id[i]) continue;
      ASSERT_LT(cp.primitive_id[i], world[k].num_faces());
      const Triangle& f = world[k].faces[cp.primitive_id[i]];
      const Vec3d q = BruteClosestOnTriangle(
          cp.point[i].cast<double>(), world[k].vertices[f[0]].cast<double>(),
          world[k].vertices[f[1]].cast<double>(), world[k].vertices[f[2]].cast<double>());
      on_triangle = on_triangle || (q - cp.point[i].cast<double>()).norm() < 1e-5;
    }
    EXPECT_TRUE(on_triangle) << "point " << i;
  }
}

TEST(RayCasterTest, ClosestPointsMatchBruteForceOnOneMesh) {
  auto scene = RayScene::FromMesh(BumpySphere(0.6f, 12, 24, 17));
  ASSERT_TRUE(scene.ok()) << scene.status();
  Rng rng(3);
  std::vector<Vec3f> points;
  for (int i = 0; i < 400; ++i) {
    points.emplace_back(rng.Uniform(-1.2, 1.2), rng.Uniform(-1.2, 1.2), rng.Uniform(-1.2, 1.2));
  }
  points.emplace_back(0, 0, 0);  // the centre: equidistant-ish to many triangles
  CheckClosestPoints(**scene, points);
}

TEST(RayCasterTest, ClosestPointsMatchBruteForceOnInstances) {
  auto scene = BuildOrDie(PosedInstances());
  Rng rng(4);
  std::vector<Vec3f> points;
  for (int i = 0; i < 400; ++i) {
    points.emplace_back(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-2, 2));
  }
  CheckClosestPoints(*scene, points);
}

TEST(RayCasterTest, ClosestPointsRespectMaxDistance) {
  auto scene = BuildOrDie(PosedInstances());
  const std::vector<TriangleMesh> world = WorldMeshes(*scene);
  Rng rng(8);
  std::vector<Vec3f> points;
  for (int i = 0; i < 300; ++i) {
    points.emplace_back(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-2, 2));
  }
  points.emplace_back(std::nanf(""), 0, 0);
  const float max_d = 0.3f;
  ClosestPoints cp;
  scene->ComputeClosestPoints(points, &cp, max_d);
  int within = 0;
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    const double expected = BruteClosestDistance(world, points[i]);
    if (expected < max_d - 1e-5) {
      ++within;
      EXPECT_NEAR(cp.distance[i], expected, 1e-5);
    } else if (expected > max_d + 1e-5) {
      EXPECT_EQ(cp.distance[i], kInf);
      EXPECT_EQ(cp.geometry_id[i], kInvalidId);
      EXPECT_EQ(cp.primitive_id[i], kInvalidId);
    }
  }
  EXPECT_GT(within, 10);
  EXPECT_EQ(cp.distance.back(), kInf);
}

TEST(RayCasterTest, HolderSwapWhileQuerying) {
  auto make_scene = [](uint32_t id, uint64_t seed) {
    auto scene = RayScene::Build({{ShapeOf(BumpySphere(0.5f, 8, 16, seed)), SE3(), id}});
    EXPECT_TRUE(scene.ok());
    return *scene;
  };
  RaySceneHolder holder;
  holder.Set(make_scene(1, 1));
  const CameraIntrinsics in{32, 24, 30.0, 30.0, 15.5, 11.5};
  const SE3 T_W_C = LookAt(Vec3d(0, -2, 0.3), Vec3d(0, 0, 0));
  std::atomic<bool> stop{false};
  std::atomic<int> queries{0}, bad{0};
  std::thread reader([&] {
    RayHits hits;
    while (!stop.load()) {
      std::shared_ptr<const RayScene> snap = holder.Get();
      snap->CastCamera(in, T_W_C, &hits);
      const uint32_t id = snap->instances()[0].geometry_id;
      int n_hit = 0;
      for (size_t i = 0; i < hits.size(); ++i) {
        if (hits.hit(i)) {
          ++n_hit;
          if (hits.geometry_id[i] != id) ++bad;
        }
      }
      if (n_hit == 0) ++bad;
      ++queries;
    }
  });
  std::shared_ptr<const RayScene> old = holder.Get();
  for (uint32_t k = 2; k < 30; ++k) {
    // Swap only after the reader finished at least one more query, so swaps
    // and queries interleave.
    const int before = queries.load();
    while (queries.load() == before) std::this_thread::yield();
    holder.Set(make_scene(k, k));
  }
  stop = true;
  reader.join();
  EXPECT_EQ(bad.load(), 0);
  // The first snapshot is still valid and still answers with its own id.
  RayHits hits;
  old->CastCamera(in, T_W_C, &hits);
  bool any = false;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (hits.hit(i)) {
      any = true;
      EXPECT_EQ(hits.geometry_id[i], 1u);
    }
  }
  EXPECT_TRUE(any);
  EXPECT_EQ(holder.Get()->instances()[0].geometry_id, 29u);
}

TEST(RayCasterTest, BuildErrorsNameTheProblem) {
  auto shape = ShapeOf(BumpySphere(0.5f, 6, 8, 1));
  {
    auto s = RayScene::Build({{shape, SE3(), 0}, {nullptr, SE3(), 1}});
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.status().message().find("instance 1"), std::string::npos) << s.status();
  }
  {
    SE3 bad = SE3::Translation(Vec3d(0, std::nan(""), 0));
    auto s = RayScene::Build({{shape, SE3(), 0}, {shape, SE3(), 1}, {shape, bad, 2}});
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.status().message().find("instance 2"), std::string::npos) << s.status();
    EXPECT_NE(s.status().message().find("finite"), std::string::npos) << s.status();
  }
  {
    Mat3d scaled = Mat3d::Identity() * 2.0;
    auto s = RayScene::Build({{shape, SE3(scaled, Vec3d::Zero()), 0}});
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.status().message().find("instance 0"), std::string::npos) << s.status();
  }
  {
    auto mesh = std::make_shared<TriangleMesh>(MakeBox(Vec3f(0, 0, 0), Vec3f(1, 1, 1)));
    mesh->faces[5][1] = 8;  // 8 vertices: index 8 is out of range
    auto s = MeshShape::Create(mesh);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.status().message().find("face 5"), std::string::npos) << s.status();
    EXPECT_NE(s.status().message().find("8"), std::string::npos) << s.status();
    EXPECT_FALSE(RayScene::FromMesh(mesh).ok());
  }
  {
    auto empty = std::make_shared<TriangleMesh>();
    empty->vertices = {Vec3f(0, 0, 0)};
    auto s = MeshShape::Create(empty);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.status().message().find("no faces"), std::string::npos) << s.status();
    EXPECT_FALSE(MeshShape::Create(nullptr).ok());
  }
}

TEST(RayCasterTest, EmptySceneMissesEverything) {
  auto scene = BuildOrDie({});
  EXPECT_EQ(scene->num_triangles(), 0u);
  const Rays rays = RandomRays(100, 1.0f, 1);
  RayHits hits;
  scene->CastRays(rays.origins, rays.directions, &hits);
  for (size_t i = 0; i < hits.size(); ++i) EXPECT_FALSE(hits.hit(i));
  scene->CastCamera(CameraIntrinsics{10, 10, 10, 10, 5, 5}, SE3(), &hits);
  ASSERT_EQ(hits.size(), 100u);
  for (size_t i = 0; i < hits.size(); ++i) EXPECT_EQ(hits.t[i], kInf);
  ClosestPoints cp;
  scene->ComputeClosestPoints(rays.origins, &cp);
  for (float d : cp.distance) EXPECT_EQ(d, kInf);
}

TEST(RayCasterTest, InvalidRaysAndSizeMismatchAreMisses) {
  auto scene = *RayScene::FromMesh(BumpySphere(0.5f, 8, 16, 2));
  std::vector<Vec3f> o = {Vec3f(0, 0, -2), Vec3f(0, 0, -2), Vec3f(std::nanf(""), 0, -2),
                          Vec3f(0, 0, -2), Vec3f(0, 0, -2)};
  std::vector<Vec3f> d = {Vec3f(0, 0, 1), Vec3f(0, 0, 0), Vec3f(0, 0, 1),
                          Vec3f(0, kInf, 1)};  // one fewer than origins
  RayHits hits, ref;
  scene->CastRays(o, d, &hits);
  reference::CastRaysReference(*scene, o, d, &ref);
  ASSERT_EQ(hits.size(), 5u);
  EXPECT_TRUE(hits.hit(0));
  for (size_t i = 1; i < 5; ++i) {
    EXPECT_FALSE(hits.hit(i)) << i;
    EXPECT_EQ(hits.t[i], kInf);
    EXPECT_EQ(hits.primitive_id[i], kInvalidId);
    EXPECT_EQ(hits.normal[i], Vec3f::Zero());
  }
  ExpectSameHits(hits, ref, "invalid rays");
  std::vector<uint8_t> occ;
  scene->Occluded(o, d, &occ);
  EXPECT_EQ(occ, (std::vector<uint8_t>{1, 0, 0, 0, 0}));
  // Empty or NaN ranges miss.
  scene->CastRays(o, d, &hits, 2.0f, 1.0f);
  EXPECT_FALSE(hits.hit(0));
  scene->CastRays(o, d, &hits, std::nanf(""), kInf);
  EXPECT_FALSE(hits.hit(0));
  // t_near beyond the front surface finds the back.
  scene->CastRays(o, d, &hits, 0.0f, kInf);
  const float front = hits.t[0];
  scene->CastRays(o, d, &hits, front + 0.01f, kInf);
  ASSERT_TRUE(hits.hit(0));
  EXPECT_GT(hits.t[0], front + 0.5f);
  EXPECT_GT(hits.normal[0].z(), 0.5f);  // the back face's outward normal points +z
  // Invalid intrinsics give an empty result; a NaN pose gives misses.
  scene->CastCamera(CameraIntrinsics{0, 10, 10, 10, 5, 5}, SE3(), &hits);
  EXPECT_EQ(hits.size(), 0u);
  scene->CastCamera(CameraIntrinsics{4, 4, 10, 10, 2, 2},
                    SE3::Translation(Vec3d(std::nan(""), 0, 0)), &hits);
  ASSERT_EQ(hits.size(), 16u);
  for (size_t i = 0; i < 16; ++i) EXPECT_FALSE(hits.hit(i));
}

TEST(RayCasterTest, BruteForceIntersectFindsNearestInRange) {
  const TriangleMesh box = MakeBox(Vec3f(-1, -1, -1), Vec3f(1, 1, 1));
  reference::BruteForceHit h;
  ASSERT_TRUE(
      reference::BruteForceIntersect(box, Vec3f(0.1f, 0.2f, -3), Vec3f(0, 0, 2), 0, kInf, &h));
  EXPECT_NEAR(h.t, 1.0f, 1e-6f);
  EXPECT_EQ(FaceNormal(box, h.primitive_id), Vec3f(0, 0, -1));
  ASSERT_TRUE(
      reference::BruteForceIntersect(box, Vec3f(0.1f, 0.2f, -3), Vec3f(0, 0, 2), 1.5f, kInf, &h));
  EXPECT_NEAR(h.t, 2.0f, 1e-6f);
  EXPECT_FALSE(
      reference::BruteForceIntersect(box, Vec3f(0.1f, 0.2f, -3), Vec3f(0, 0, 2), 0, 0.9f, &h));
  EXPECT_FALSE(reference::BruteForceIntersect(box, Vec3f(3, 0, -3), Vec3f(0, 0, 1), 0, kInf, &h));
  EXPECT_GE(RayCasterThreads(), 1);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    EXPECT_EQ(RayCasterThreads(), 1);
    // Queries still work (and Embree's device creation must not wait for
    // more threads than allowed).
    auto scene = RayScene::FromMesh(BumpySphere(0.5f, 6, 8, 3));
    ASSERT_TRUE(scene.ok());
    RayHits hits;
    (*scene)->CastCamera(CameraIntrinsics{16, 16, 16, 16, 7.5, 7.5},
                         SE3::Translation(Vec3d(0, 0, -2)), &hits);
    EXPECT_TRUE(hits.hit(16 * 8 + 8));
  }
}

}  // namespace
}  // namespace ngf::geometry
