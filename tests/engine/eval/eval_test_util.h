// Shared fixtures of the eval tests: the object library, one simulated scene,
// a finely tessellated cube and grasp builders.
#ifndef NGF_TESTS_ENGINE_EVAL_EVAL_TEST_UTIL_H_
#define NGF_TESTS_ENGINE_EVAL_EVAL_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/grasp/grasp.h"
#include "ngf/sim/object_library.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"
#include "testing/test_paths.h"

namespace ngf::eval::testing {

inline std::shared_ptr<sim::ObjectLibrary> SharedLibrary() {
  static std::shared_ptr<sim::ObjectLibrary> lib = [] {
    auto l = sim::ObjectLibrary::Load(ngf::testing::ObjectsDir());
    EXPECT_TRUE(l.ok()) << l.status();
    return l.ok() ? *l : nullptr;
  }();
  return lib;
}

// Scene 100 (test-seen objects), seed 0, built once per test binary.
inline std::shared_ptr<const sim::SimWorld> SharedWorld() {
  static std::shared_ptr<const sim::SimWorld> world = []() -> std::shared_ptr<const sim::SimWorld> {
    auto lib = SharedLibrary();
    if (lib == nullptr) return nullptr;
    auto scene = sim::GenerateScene(*lib, 100, 0);
    EXPECT_TRUE(scene.ok()) << scene.status();
    if (!scene.ok()) return nullptr;
    auto w = sim::SimWorld::Create(lib, *scene);
    EXPECT_TRUE(w.ok()) << w.status();
    return w.ok() ? *w : nullptr;
  }();
  return world;
}

// An axis-aligned cube of side 2·half centred at the origin whose faces are
// n × n grids of small triangles with their own vertices (sharp edges: every
// vertex normal is its face's normal). geometry::MakeBox's 8-vertex cube would
// give only 8 model points (every grasp "empty") and blended corner normals.
inline std::shared_ptr<const TriangleMesh> MakeTessellatedCube(float half, int n) {
  auto mesh = std::make_shared<TriangleMesh>();
  const std::array<std::array<Vec3f, 3>, 6> faces = {{
      {Vec3f(1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, 0, 1)},
      {Vec3f(-1, 0, 0), Vec3f(0, 0, 1), Vec3f(0, 1, 0)},
      {Vec3f(0, 1, 0), Vec3f(0, 0, 1), Vec3f(1, 0, 0)},
      {Vec3f(0, -1, 0), Vec3f(1, 0, 0), Vec3f(0, 0, 1)},
      {Vec3f(0, 0, 1), Vec3f(1, 0, 0), Vec3f(0, 1, 0)},
      {Vec3f(0, 0, -1), Vec3f(0, 1, 0), Vec3f(1, 0, 0)},
  }};
  for (const auto& f : faces) {
    const uint32_t base = static_cast<uint32_t>(mesh->vertices.size());
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) {
        const float a = -1.0f + 2.0f * i / n, b = -1.0f + 2.0f * j / n;
        mesh->vertices.push_back(half * (f[0] + a * f[1] + b * f[2]));
      }
    }
    auto idx = [&](int i, int j) { return base + static_cast<uint32_t>(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        mesh->faces.push_back({idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)});
        mesh->faces.push_back({idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)});
      }
    }
  }
  return mesh;
}

// A 5 cm cube resting on the table at the origin (object id 7), with table points.
inline EvalScene MakeCubeScene(const Vec3d& center_xy = Vec3d::Zero(), int object_id = 7) {
  static std::shared_ptr<const TriangleMesh> cube = MakeTessellatedCube(0.025f, 25);
  auto scene = EvalScene::Create(
      {{object_id, SE3::Translation(Vec3d(center_xy.x(), center_xy.y(), 0.025)), cube}});
  EXPECT_TRUE(scene.ok()) << scene.status();
  return *scene;
}

// Rotation [x y z] with approach x and closing y (orthogonalised), z = x × y.
inline Mat3d GraspRotation(const Vec3d& approach, const Vec3d& closing) {
  const Vec3d x = approach.normalized();
  const Vec3d y = (closing - closing.dot(x) * x).normalized();
  Mat3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = x.cross(y);
  return R;
}

// A top-down grasp (approach −z) whose fingertip midpoint is `fingertip`.
inline grasp::Grasp TopDownGrasp(const Vec3d& fingertip, const Vec3d& closing, double width,
                                 double depth = 0.02, double score = 0.9) {
  grasp::Grasp g;
  g.score = score;
  g.width = width;
  g.depth = depth;
  g.R = GraspRotation(Vec3d(0, 0, -1), closing);
  g.t = fingertip - depth * g.R.col(0);
  return g;
}

inline Mat3d RandomRotation(Rng* rng) {
  Quatd q(rng->Normal(), rng->Normal(), rng->Normal(), rng->Normal());
  return q.normalized().toRotationMatrix();
}

// Random grasps near the objects: t within 2 cm of a random model point,
// uniformly random rotation, width U(0.01, 0.1), depth U(0.01, 0.04), score U(0, 1).
inline grasp::GraspGroup RandomGraspsNearObjects(const EvalScene& scene, int n, uint64_t seed) {
  Rng rng(seed);
  grasp::GraspGroup group;
  for (int i = 0; i < n; ++i) {
    const EvalObject& o = scene.objects()[rng.UniformInt(scene.num_objects())];
    const Vec3d p = o.points_W[rng.UniformInt(o.points_W.size())];
    Vec3d offset;
    do {
      offset = Vec3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    } while (offset.squaredNorm() > 1.0);
    grasp::Grasp g;
    g.score = rng.Uniform();
    g.width = rng.Uniform(0.01, 0.1);
    g.depth = rng.Uniform(0.01, 0.04);
    g.R = RandomRotation(&rng);
    g.t = p + 0.02 * offset;
    group.Add(g);
  }
  return group;
}

}  // namespace ngf::eval::testing

#endif  // NGF_TESTS_ENGINE_EVAL_EVAL_TEST_UTIL_H_
