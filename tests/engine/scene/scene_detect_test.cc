// Scene::Detect, the rendered-depth graspness variant of Observe, and the geometry-predicted
// comparison sampler, on the sphere-on-a-table fixture.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "ngf/geometry/mesh_ops.h"
#include "ngf/graspness/geometric_model.h"
#include "ngf/scene/geometry_graspness.h"
#include "ngf/scene/scene.h"
#include "testing/sphere_scene.h"

namespace ngf::scene {
namespace {

using ::ngf::testing::SphereScene;

SceneConfig SmallConfig() {
  SceneConfig c;
  c.mapper.field.bounds_W = Bounds3f(Vec3f(-0.15f, -0.15f, -0.01f), Vec3f(0.15f, 0.15f, 0.15f));
  c.mapper.first_view_iterations = 80;
  c.mapper.iterations_per_phase = 20;
  c.mapper.rays_per_iteration = 800;
  c.mapper.seed = 5;
  c.mapper.num_slots = 2;
  return c;
}

SE3 View(int k) {
  const double a = k * 2.1 + 0.3;
  return LookAt(Vec3d(0.25 * std::cos(a), 0.25 * std::sin(a), 0.3), Vec3d(0, 0, 0.03));
}

std::shared_ptr<const graspness::GraspnessModel> Geometric() {
  auto m = graspness::GeometricGraspnessModel::Create();
  EXPECT_TRUE(m.ok());
  return std::shared_ptr<const graspness::GraspnessModel>(std::move(*m));
}

TEST(SceneDetectTest, NeedsAMeshThenFindsGraspsOnTheSphere) {
  auto scene = Scene::Create(SmallConfig(), Geometric());
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto none = (*scene)->Detect();
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), absl::StatusCode::kFailedPrecondition);
  const SphereScene sphere;
  for (int k = 0; k < 3; ++k) ASSERT_TRUE((*scene)->Observe(sphere.Render(View(k), 4)).ok());
  grasp::DetectionStats stats;
  auto grasps = (*scene)->Detect({}, &stats);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  ASSERT_GT(grasps->size(), 0u) << stats.detect.seeds << " seeds";
  EXPECT_LE(stats.detect.seeds, 1024);
  // Grasps close across the sphere (8 cm + margin at most) near its surface, above the table.
  for (const grasp::Grasp& g : *grasps) {
    EXPECT_LE(g.width, 0.1);
    EXPECT_NEAR((g.t - Vec3d(0, 0, SphereScene::kRadius)).norm(), SphereScene::kRadius, 0.01);
  }
  // A threshold nothing reaches: no seeds, an empty result, no error.
  grasp::DetectionConfig strict;
  strict.seeds.threshold = 1.0f;
  auto empty = (*scene)->Detect(strict);
  ASSERT_TRUE(empty.ok()) << empty.status();
  EXPECT_TRUE(empty->empty());
}

TEST(SceneDetectTest, RenderedDepthTargetsTrainGraspness) {
  SceneConfig c = SmallConfig();
  c.graspness_on_rendered_depth = true;
  auto scene = Scene::Create(c, Geometric());
  ASSERT_TRUE(scene.ok());
  const SphereScene sphere;
  for (int k = 0; k < 2; ++k) {
    auto st = (*scene)->Observe(sphere.Render(View(k), 4));
    ASSERT_TRUE(st.ok()) << st.status();
    EXPECT_EQ(st->mapping.target_error, "");
    EXPECT_GT(st->mapping.target_s, 0.0);
    EXPECT_GT(st->mapping.phase_b.iterations, 0);
  }
  // The keyframe holds the rendered-depth target: graspness on the sphere, none on the table.
  const mapping::Keyframe& kf = (*scene)->mapper().keyframes().back();
  const int w = kf.intrinsics.width, h = kf.intrinsics.height;
  float max_g = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) max_g = std::max(max_g, kf.graspness(u, v));
  }
  EXPECT_GT(max_g, 0.3f);
  SceneConfig bad = SmallConfig();
  bad.rendered_graspness_downsample = 0;
  EXPECT_FALSE(Scene::Create(bad, Geometric()).ok());
}

TEST(GeometryGraspnessTest, SeenTopsScoreAndUnseenFacesStayZero) {
  // A 5 cm box on the table seen from straight above: its top is graspable, its bottom unseen.
  auto box = std::make_shared<TriangleMesh>(
      geometry::MakeBox(Vec3f(-0.025f, -0.025f, 0), Vec3f(0.025f, 0.025f, 0.05f)));
  auto table = geometry::MakeBox(Vec3f(-0.2f, -0.2f, -0.01f), Vec3f(0.2f, 0.2f, 0));
  auto mesh = std::make_shared<TriangleMesh>(geometry::Merge({box.get(), &table}));
  auto K = CameraIntrinsics::RealSenseD435().Downsampled(4);
  ASSERT_TRUE(K.ok());
  const std::vector<SE3> views = {LookAt(Vec3d(0, 0.001, 0.45), Vec3d(0, 0, 0))};
  auto out = GeometryPredictedGraspnessMesh(mesh, *Geometric(), *K, views);
  ASSERT_TRUE(out.ok()) << out.status();
  const std::vector<float>* g = (*out)->FindScalar("graspness");
  ASSERT_NE(g, nullptr);
  float top = 0, bottom = 0;
  for (size_t v = 0; v < 8; ++v) {  // the box's 8 corners come first
    const float z = (*out)->vertices[v].z();
    (z > 0.04f ? top : bottom) = std::max(z > 0.04f ? top : bottom, (*g)[v]);
  }
  EXPECT_GT(top, 0.2f);
  EXPECT_EQ(bottom, 0.0f);
  EXPECT_FALSE(GeometryPredictedGraspnessMesh(mesh, *Geometric(), *K, {}).ok());
  EXPECT_FALSE(
      GeometryPredictedGraspnessMesh(std::make_shared<TriangleMesh>(), *Geometric(), *K, views)
          .ok());
}

}  // namespace
}  // namespace ngf::scene
