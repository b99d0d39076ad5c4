// The GraspNet export (sim/graspnet_export.h, sim/graspnet_models.h) holds every file
// graspnetAPI's GraspNetEval opens, in forms ngf's readers (the same formats dex-net and
// Open3D read) accept, and the graspnet contact model evaluates on it.
#include "ngf/sim/graspnet_export.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "absl/strings/str_format.h"
#include "engine/eval/eval_test_util.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/eval/evaluator.h"
#include "ngf/io/file.h"
#include "ngf/io/npy.h"
#include "ngf/io/obj.h"
#include "ngf/io/ply.h"
#include "ngf/io/sdf_file.h"
#include "ngf/sim/graspnet_models.h"
#include "ngf/sim/perception_space.h"
#include "testing/test_paths.h"

namespace ngf::eval {
namespace {

using ::testing::HasSubstr;

class GraspNetExportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto world = testing::SharedWorld();
    ASSERT_NE(world, nullptr);
    auto space = sim::PerceptionSpace::Create();
    ASSERT_TRUE(space.ok());
    sim::SensorConfig sensor_config;
    auto k = CameraIntrinsics::RealSenseD435().Downsampled(8);
    ASSERT_TRUE(k.ok());
    sensor_config.intrinsics = *k;
    root_ = new std::string(ngf::testing::MakeTempDir());
    ASSERT_TRUE(
        sim::ExportGraspNetScene(*world, *space, sim::RgbdSensor(sensor_config), *root_, {64})
            .ok());
    std::vector<int> ids;
    for (const sim::SceneObject& o : world->scene().objects) ids.push_back(o.object_id);
    auto stats = sim::ExportGraspNetModels(*testing::SharedLibrary(), *root_, ids);
    ASSERT_TRUE(stats.ok()) << stats.status();
    EXPECT_EQ(stats->written, static_cast<int>(std::set<int>(ids.begin(), ids.end()).size()));
  }
  static void TearDownTestSuite() { delete root_; }
  static std::string* root_;
};
std::string* GraspNetExportTest::root_ = nullptr;

// Every file GraspNetEval.eval_scene opens: view 0's annotation (the object list) and each
// view's, camera_poses.npy, cam0_wrt_table.npy, and per object nontextured.ply (Open3D),
// textured.obj (dex-net ObjFile) and textured.sdf (dex-net SdfFile).
TEST_F(GraspNetExportTest, HoldsEveryFileGraspnetApiOpens) {
  const int scene_id = testing::SharedWorld()->scene().scene_id;
  const std::string cam = absl::StrFormat("%s/scenes/scene_%04d/realsense", *root_, scene_id);
  for (const char* f : {"camera_poses.npy", "cam0_wrt_table.npy", "camK.npy"}) {
    auto a = io::ReadNpy(cam + "/" + f);
    EXPECT_TRUE(a.ok()) << f << ": " << a.status();
  }
  auto reader = io::GraspNetSceneReader::Open(*root_, scene_id);
  ASSERT_TRUE(reader.ok()) << reader.status();
  for (int v = 0; v < 256; v += 51) {
    auto poses = reader->ReadAnnotation(v);
    ASSERT_TRUE(poses.ok()) << "view " << v << ": " << poses.status();
    EXPECT_EQ(poses->size(), testing::SharedWorld()->scene().objects.size());
  }
  EXPECT_TRUE(reader->HasView(64));
  EXPECT_FALSE(reader->HasView(0));  // annotations of every view, images of the chosen ones
  auto objects = reader->ReadAnnotation(0);
  ASSERT_TRUE(objects.ok());
  for (const io::GraspNetObjectPose& o : *objects) {
    const std::string dir = sim::GraspNetModelDir(*root_, o.object_id);
    auto ply = io::ReadPly(dir + "/nontextured.ply");
    ASSERT_TRUE(ply.ok()) << ply.status();
    auto obj = io::ReadObj(dir + "/textured.obj");
    ASSERT_TRUE(obj.ok()) << obj.status();
    EXPECT_EQ(obj->vertices, ply->vertices);
    EXPECT_EQ(obj->faces, ply->faces);
    auto sdf = io::ReadSdf(dir + "/textured.sdf");
    ASSERT_TRUE(sdf.ok()) << sdf.status();
    EXPECT_EQ(sdf->dims, Vec3i(100, 100, 100));
    auto check = sim::CheckGraspNetModel(*root_, o.object_id);
    ASSERT_TRUE(check.ok()) << check.status();
    EXPECT_THAT(check->problems, ::testing::IsEmpty()) << "object " << o.object_id;
    EXPECT_EQ(check->sdf.sign_mismatches, 0u) << "object " << o.object_id;
  }
}

TEST_F(GraspNetExportTest, ReusesCurrentModelsAndRebuildsStaleOnes) {
  const int id = testing::SharedWorld()->scene().objects[0].object_id;
  auto again = sim::ExportGraspNetModels(*testing::SharedLibrary(), *root_, {id, id});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->reused, 1);
  EXPECT_EQ(again->written, 0);
  const std::string dir = sim::GraspNetModelDir(*root_, id);
  ASSERT_TRUE(io::WriteFileAtomic(dir + "/ngf_model.json", "{}\n").ok());
  again = sim::ExportGraspNetModels(*testing::SharedLibrary(), *root_, {id});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->written, 1);
  // A corrupt SDF is reported naming the file.
  const std::string other = ngf::testing::MakeTempDir();
  std::filesystem::create_directories(other + "/models/007");
  for (const char* f : {"nontextured.ply", "textured.obj"}) {
    std::filesystem::copy_file(dir + "/" + f, other + "/models/007/" + f);
  }
  ngf::testing::WriteFileBytes(other + "/models/007/textured.sdf", "100 100 100\n0 0 0\n");
  auto bad = sim::CheckGraspNetModel(other, 7);
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("models/007/textured.sdf"));
  EXPECT_THAT(bad.status().message(), HasSubstr("dx"));
}

// Evaluating with the graspnet contact model reads the exported SDFs; they equal the ones
// computed from the library meshes, so both loaders give the same verdicts.
TEST_F(GraspNetExportTest, GraspnetContactsReadTheExportedSdfs) {
  auto world = testing::SharedWorld();
  auto reader = io::GraspNetSceneReader::Open(*root_, world->scene().scene_id);
  ASSERT_TRUE(reader.ok());
  EvalSceneOptions from_files, computed;
  from_files.sdf_loader = DatasetSdfLoader(*root_);
  computed.sdf_loader = ComputedSdfLoader();
  auto a = EvalScene::FromGraspNetView(*reader, 64, DatasetMeshLoader(*root_), from_files);
  ASSERT_TRUE(a.ok()) << a.status();
  auto b = EvalScene::FromSimWorld(*world, computed);
  ASSERT_TRUE(b.ok()) << b.status();
  ASSERT_EQ(a->num_objects(), b->num_objects());
  for (size_t o = 0; o < a->num_objects(); ++o) {
    ASSERT_NE(a->objects()[o].sdf, nullptr);
    EXPECT_EQ(a->objects()[o].sdf->grid().values, b->objects()[o].sdf->grid().values);
    EXPECT_EQ(a->objects()[o].sdf->grid().origin, b->objects()[o].sdf->grid().origin);
  }
  // Antipodal grasps across each object's centre: evaluated by both contact models.
  grasp::GraspGroup grasps;
  for (const EvalObject& o : b->objects()) {
    grasp::Grasp g = testing::TopDownGrasp(o.T_W_O * Vec3d::Zero(), Vec3d(1, 0, 0), 0.1, 0.01);
    grasps.Add(g);
  }
  EvalConfig mesh_config, graspnet_config;
  graspnet_config.contacts = ContactModel::kGraspNet;
  auto m = EvaluateGrasps(*b, grasps, mesh_config);
  auto g = EvaluateGrasps(*b, grasps, graspnet_config);
  ASSERT_TRUE(m.ok() && g.ok());
  ASSERT_EQ(m->grasps.size(), g->grasps.size());
  // Without SDFs the graspnet model is refused, naming the object.
  auto none = EvalScene::FromSimWorld(*world);
  ASSERT_TRUE(none.ok());
  auto refused = EvaluateGrasps(*none, grasps, graspnet_config);
  ASSERT_FALSE(refused.ok());
  EXPECT_THAT(refused.status().message(), HasSubstr("SDF"));
}

}  // namespace
}  // namespace ngf::eval
