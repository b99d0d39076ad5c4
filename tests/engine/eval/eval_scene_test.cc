#include "ngf/eval/eval_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "engine/eval/eval_test_util.h"
#include "ngf/eval/evaluator.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/io/ply.h"
#include "ngf/sim/graspnet_export.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"

namespace ngf::eval {
namespace {

TEST(VoxelDownsampleTest, OnePointPerVoxelAtTheCentroid) {
  // Grid origin = min − voxel/2 = (−0.5, −0.5, −0.5) for voxel 1.
  const std::vector<Vec3d> pts = {{0, 0, 0},       {0.4, 0, 0}, {0.2, 0.3, 0}, {1.0, 0, 0},
                                  {1.2, 0.1, 0.2}, {5, 5, 5},   {NAN, 0, 0}};
  const std::vector<Vec3d> out = VoxelDownsample(pts, 1.0);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_TRUE(out[0].isApprox(Vec3d(0.2, 0.1, 0.0)));  // first voxel: mean of three
  EXPECT_TRUE(out[1].isApprox(Vec3d(1.1, 0.05, 0.1)));
  EXPECT_TRUE(out[2].isApprox(Vec3d(5, 5, 5)));
  // Voxel boundaries: 0.4 and 0.6 fall on either side of x = 0.5.
  EXPECT_EQ(VoxelDownsample({{0, 0, 0}, {0.4, 0, 0}, {0.6, 0, 0}}, 1.0).size(), 2u);
  EXPECT_TRUE(VoxelDownsample({}, 0.008).empty());
}

TEST(TablePointsTest, MatchesCreateTablePoints) {
  const auto table = DefaultTablePoints();
  ASSERT_EQ(table->size(), 125u * 125u * 6u);
  Bounds3d b;
  for (const Vec3d& p : *table) b.Extend(p);
  EXPECT_NEAR(b.min.x(), -0.5, 1e-12);
  EXPECT_NEAR(b.max.x(), 0.5, 1e-12);
  EXPECT_NEAR(b.min.y(), -0.5, 1e-12);
  EXPECT_NEAR(b.max.y(), 0.5, 1e-12);
  EXPECT_NEAR(b.min.z(), -0.05, 1e-12);
  EXPECT_NEAR(b.max.z(), 0.0, 1e-12);
  // linspace spacing: 1/124 in x, y; 0.01 in z; y outermost, z innermost.
  EXPECT_NEAR((*table)[1].z() - (*table)[0].z(), 0.01, 1e-12);
  EXPECT_NEAR((*table)[6].x() - (*table)[0].x(), 1.0 / 124, 1e-12);
  EXPECT_NEAR((*table)[6 * 125].y() - (*table)[0].y(), 1.0 / 124, 1e-12);
  int top = 0;
  for (const Vec3d& p : *table) top += std::abs(p.z()) < 1e-12;
  EXPECT_EQ(top, 125 * 125);
  EXPECT_EQ(DefaultTablePoints().get(), table.get());  // shared
}

TEST(EvalSceneTest, CubeModelAndScenePoints) {
  const EvalScene scene = testing::MakeCubeScene();
  ASSERT_EQ(scene.num_objects(), 1u);
  const EvalObject& o = scene.objects()[0];
  EXPECT_EQ(o.object_id, 7);
  // 5 cm faces sampled every 2 mm, downsampled at 8 mm: about 6 × 7² points.
  EXPECT_GT(o.model->points_O.size(), 150u);
  EXPECT_LT(o.model->points_O.size(), 600u);
  ASSERT_EQ(o.points_W.size(), o.model->points_O.size());
  for (size_t i = 0; i < o.points_W.size(); ++i) {
    EXPECT_TRUE(o.points_W[i].isApprox(o.model->points_O[i] + Vec3d(0, 0, 0.025)));
    EXPECT_LE(o.model->points_O[i].cwiseAbs().maxCoeff(), 0.025 + 1e-6);
  }
  EXPECT_EQ(scene.num_model_points(), o.points_W.size());
  EXPECT_EQ(scene.scene_points_W().size(), o.points_W.size() + scene.table_points_W().size());
  EXPECT_EQ(scene.FindObject(7), 0);
  EXPECT_EQ(scene.FindObject(8), -1);
  const Bounds3d& b = scene.object_bounds_E(0);
  EXPECT_NEAR(b.min.z(), 0.0, 0.005);
  EXPECT_NEAR(b.max.z(), 0.05, 0.005);
}

TEST(EvalSceneTest, RejectsBadInput) {
  auto cube = testing::MakeTessellatedCube(0.025f, 4);
  EXPECT_FALSE(EvalScene::Create({{1, SE3::Identity(), nullptr}}).ok());
  SE3 bad = SE3::Identity();
  bad.R()(0, 0) = 3;
  auto st = EvalScene::Create({{1, SE3::Identity(), cube}, {2, bad, cube}}).status();
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("object 1"), std::string::npos) << st;
  auto no_faces = std::make_shared<TriangleMesh>();
  no_faces->vertices = {Vec3f(0, 0, 0)};
  EXPECT_FALSE(EvalScene::Create({{1, SE3::Identity(), no_faces}}).ok());
}

TEST(EvalSceneTest, ModelCacheSharesRepeatedMeshes) {
  auto cube = testing::MakeTessellatedCube(0.025f, 10);
  EvalModelCache cache;
  EvalSceneOptions options;
  options.cache = &cache;
  auto a = EvalScene::Create({{1, SE3::Translation(Vec3d(0.1, 0, 0.025)), cube},
                              {1, SE3::Translation(Vec3d(-0.1, 0, 0.025)), cube}},
                             options);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(cache.size(), 1u);
  EXPECT_EQ(a->objects()[0].model.get(), a->objects()[1].model.get());
  auto b = EvalScene::Create({{1, SE3::Translation(Vec3d(0, 0, 0.025)), cube}}, options);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->objects()[0].model.get(), a->objects()[0].model.get());
  // Without a shared cache the mesh is still processed once per scene.
  auto c =
      EvalScene::Create({{1, SE3::Identity(), cube}, {2, SE3::Translation(Vec3d(1, 0, 0)), cube}});
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->objects()[0].model.get(), c->objects()[1].model.get());
}

TEST(EvalSceneTest, FromSimWorldUsesLibraryMeshes) {
  auto world = testing::SharedWorld();
  ASSERT_NE(world, nullptr);
  auto scene = EvalScene::FromSimWorld(*world);
  ASSERT_TRUE(scene.ok()) << scene.status();
  ASSERT_EQ(scene->num_objects(), world->scene().objects.size());
  for (size_t i = 0; i < scene->num_objects(); ++i) {
    const EvalObject& o = scene->objects()[i];
    EXPECT_EQ(o.object_id, world->scene().objects[i].object_id);
    EXPECT_LT(o.T_W_O.MaxAbsDiff(world->scene().objects[i].T_W_O), 1e-15);
    auto lib_obj = world->library().Get(o.object_id);
    ASSERT_TRUE(lib_obj.ok());
    EXPECT_EQ(o.model->mesh.get(), (*lib_obj)->mesh.get());
    // Library meshes are dense enough: hundreds of 8 mm voxels per object.
    EXPECT_GT(o.model->points_O.size(), 20u) << "object " << o.object_id;
    EXPECT_LT(o.model->points_O.size(), o.mesh().vertices.size());
  }
  EXPECT_TRUE(scene->crop_frame_W().MaxAbsDiff(SE3::Identity()) == 0);
  EXPECT_FALSE(scene->camera_pose().has_value());
}

TEST(EvalSceneTest, LibraryAndDatasetLoaders) {
  auto lib = testing::SharedLibrary();
  ASSERT_NE(lib, nullptr);
  const MeshLoader from_lib = LibraryMeshLoader(lib);
  auto m = from_lib(0);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_GT((*m)->faces.size(), 100u);
  EXPECT_FALSE(from_lib(100000).ok());

  const std::string root = ngf::testing::MakeTempDir();
  std::filesystem::create_directories(root + "/models/005");
  ASSERT_EQ(DatasetModelPath(root, 5), root + "/models/005/nontextured.ply");
  ASSERT_TRUE(io::WritePly(DatasetModelPath(root, 5), **m).ok());
  const MeshLoader from_root = DatasetMeshLoader(root);
  auto d = from_root(5);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ((*d)->vertices.size(), (*m)->vertices.size());
  auto again = from_root(5);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->get(), d->get());  // read once
  auto missing = from_root(6);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("models/006/nontextured.ply"), std::string::npos)
      << missing.status();
}

// (g) A scene exported as a GraspNet folder evaluates like the simulated one.
TEST(EvalSceneTest, GraspNetFolderViewMatchesSimScene) {
  auto world = testing::SharedWorld();
  ASSERT_NE(world, nullptr);
  auto space = sim::PerceptionSpace::Create();
  ASSERT_TRUE(space.ok());
  sim::SensorConfig sensor_config;
  auto k = CameraIntrinsics::RealSenseD435().Downsampled(4);
  ASSERT_TRUE(k.ok());
  sensor_config.intrinsics = *k;
  const sim::RgbdSensor sensor(sensor_config);
  const std::string root = ngf::testing::MakeTempDir();
  ASSERT_TRUE(sim::ExportGraspNetScene(*world, *space, sensor, root, {0, 100}).ok());
  auto reader = io::GraspNetSceneReader::Open(root, world->scene().scene_id);
  ASSERT_TRUE(reader.ok()) << reader.status();

  EvalModelCache cache;
  EvalSceneOptions options;
  options.cache = &cache;
  auto sim_scene = EvalScene::FromSimWorld(*world, options);
  ASSERT_TRUE(sim_scene.ok()) << sim_scene.status();
  const MeshLoader loader = LibraryMeshLoader(testing::SharedLibrary());
  for (int view : {0, 100}) {
    auto folder = EvalScene::FromGraspNetView(*reader, view, loader, options);
    ASSERT_TRUE(folder.ok()) << folder.status();
    ASSERT_EQ(folder->num_objects(), sim_scene->num_objects());
    for (size_t i = 0; i < folder->num_objects(); ++i) {
      const EvalObject& a = sim_scene->objects()[i];
      const EvalObject& b = folder->objects()[i];
      EXPECT_EQ(a.object_id, b.object_id);
      EXPECT_LT(a.T_W_O.MaxAbsDiff(b.T_W_O), 1e-6) << "view " << view << " object " << i;
      EXPECT_EQ(a.model.get(), b.model.get());  // same library mesh, cached
      ASSERT_EQ(a.points_W.size(), b.points_W.size());
      for (size_t p = 0; p < a.points_W.size(); p += 37) {
        EXPECT_LT((a.points_W[p] - b.points_W[p]).norm(), 1e-6);
      }
    }
    ASSERT_TRUE(folder->camera_pose().has_value());
    EXPECT_LT(folder->camera_pose()->MaxAbsDiff(space->pose(view)), 1e-6);
    EXPECT_LT(folder->crop_frame_W().MaxAbsDiff(space->pose(view)), 1e-6);

    // Grasps dumped in the view's camera frame (graspnetAPI convention),
    // brought back to W, evaluate like the W grasps on the sim scene with
    // the same crop frame.
    const grasp::GraspGroup grasps_W = testing::RandomGraspsNearObjects(*sim_scene, 200, 5 + view);
    const SE3 T_W_C = *folder->camera_pose();
    const grasp::GraspGroup grasps_C = grasps_W.Transformed(T_W_C.inverse());
    EvalScene sim_same_crop = *sim_scene;
    sim_same_crop.set_crop_frame(T_W_C);
    auto ea = EvaluateGrasps(sim_same_crop, grasps_W);
    auto eb = EvaluateGrasps(*folder, grasps_C.Transformed(T_W_C));
    ASSERT_TRUE(ea.ok() && eb.ok());
    ASSERT_EQ(ea->grasps.size(), eb->grasps.size());
    for (size_t i = 0; i < ea->grasps.size(); ++i) {
      EXPECT_EQ(ea->grasps[i].input_index, eb->grasps[i].input_index);
      EXPECT_EQ(ea->grasps[i].object_id, eb->grasps[i].object_id);
      EXPECT_EQ(ea->grasps[i].collided, eb->grasps[i].collided);
      EXPECT_EQ(ea->grasps[i].empty, eb->grasps[i].empty);
      EXPECT_EQ(ea->grasps[i].friction, eb->grasps[i].friction);
    }
    EXPECT_EQ(ea->precision, eb->precision);

    // One grasp well inside the crop boxes gives the same result whichever
    // frame the crop uses (W for the sim scene, the camera for the folder).
    const EvalObject& o = sim_scene->objects()[0];
    Bounds3d ob;
    for (const Vec3d& p : o.points_W) ob.Extend(p);
    const grasp::Grasp g = testing::TopDownGrasp(
        Vec3d(ob.Center().x(), ob.Center().y(), ob.max.z() - 0.015), Vec3d(1, 0, 0), 0.1, 0.015);
    auto fa = EvaluateGrasps(*sim_scene, grasp::GraspGroup({g}));
    auto fb = EvaluateGrasps(*folder, grasp::GraspGroup({g}));
    ASSERT_TRUE(fa.ok() && fb.ok());
    EXPECT_EQ(fa->grasps[0].object_id, fb->grasps[0].object_id);
    EXPECT_EQ(fa->grasps[0].collided, fb->grasps[0].collided);
    EXPECT_EQ(fa->grasps[0].empty, fb->grasps[0].empty);
    EXPECT_EQ(fa->grasps[0].friction, fb->grasps[0].friction);
  }
  EXPECT_EQ(cache.size(), sim_scene->num_objects());  // assuming distinct objects
  EXPECT_FALSE(EvalScene::FromGraspNetView(*reader, 256, loader).ok());
  // Every view's annotation is exported (graspnetAPI reads view 0's object list), images or not.
  EXPECT_TRUE(EvalScene::FromGraspNetView(*reader, 5, loader).ok());
}

}  // namespace
}  // namespace ngf::eval
