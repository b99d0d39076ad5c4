#include "ngf/scene/scene.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "ngf/core/status.h"
#include "ngf/io/ply.h"
#include "testing/sphere_scene.h"
#include "testing/test_paths.h"

namespace ngf::scene {
namespace {

using ::ngf::testing::SphereScene;

// A real GraspnessModel: 0.8 on sphere pixels (label 1), 0 elsewhere.
class LabelModel : public graspness::GraspnessModel {
 public:
  absl::StatusOr<FloatImage> Predict(const RgbdFrame& f) const override {
    if (f.label.empty()) return absl::InvalidArgumentError("frame has no labels");
    FloatImage g(f.depth_m.width(), f.depth_m.height(), 1, 0.0f);
    for (size_t i = 0; i < g.num_pixels(); ++i) g.data()[i] = f.label.data()[i] == 1 ? 0.8f : 0;
    return g;
  }
  std::string name() const override { return "label-model"; }
};

SceneConfig SmallConfig() {
  SceneConfig c;
  c.mapper.field.bounds_W = Bounds3f(Vec3f(-0.15f, -0.15f, -0.01f), Vec3f(0.15f, 0.15f, 0.15f));
  c.mapper.first_view_iterations = 60;
  c.mapper.iterations_per_phase = 10;
  c.mapper.rays_per_iteration = 500;
  c.mapper.seed = 11;
  c.mapper.num_slots = 2;
  return c;
}

SE3 View(int k) {
  const double a = k * 2.1 + 0.3;
  return LookAt(Vec3d(0.25 * std::cos(a), 0.25 * std::sin(a), 0.25), Vec3d(0, 0, 0.03));
}

std::string ReadAll(const std::string& path) { return ::ngf::testing::ReadFileBytes(path); }

// A SmallConfig scene that has observed views 0 and 1 of the sphere.
absl::StatusOr<std::unique_ptr<Scene>> TwoViewScene(
    std::shared_ptr<const graspness::GraspnessModel> model) {
  NGF_ASSIGN_OR_RETURN(auto scene, Scene::Create(SmallConfig(), std::move(model)));
  SphereScene sphere;
  for (int v = 0; v < 2; ++v) {
    NGF_RETURN_IF_ERROR(scene->Observe(sphere.Render(View(v), 8)).status());
  }
  return scene;
}

bool SameField(const field::NeuralGraspnessField& a, const field::NeuralGraspnessField& b) {
  for (int br = 0; br < field::kNumBranches; ++br) {
    const auto pa = a.planes(br).data(), pb = b.planes(br).data();
    if (!std::equal(pa.begin(), pa.end(), pb.begin(), pb.end())) return false;
    const auto da = a.decoder(br).params(), db = b.decoder(br).params();
    if (!std::equal(da.begin(), da.end(), db.begin(), db.end())) return false;
  }
  return a.beta() == b.beta();
}

TEST(SceneTest, ObserveRefreshesMeshAndEmbreeScene) {
  auto model = std::make_shared<LabelModel>();
  auto scene = Scene::Create(SmallConfig(), model);
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_EQ((*scene)->ray_scene(), nullptr);
  EXPECT_EQ((*scene)->ExportMesh().num_faces(), 0u);
  SphereScene sphere;
  auto st = (*scene)->Observe(sphere.Render(View(0), 8));
  ASSERT_TRUE(st.ok()) << st.status();
  EXPECT_EQ(st->mapping.phase_a.iterations, 60);
  EXPECT_EQ(st->mapping.phase_b.iterations, 60);
  EXPECT_GT(st->mesh.faces, 100);
  EXPECT_GT(st->mesh_ms, 0);
  EXPECT_GE(st->total_ms, st->mapping_ms + st->mesh_ms);
  auto first = (*scene)->ray_scene();
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->num_triangles(), static_cast<size_t>(st->mesh.faces));
  EXPECT_EQ((*scene)->mapper().surface_guide(), first);

  // A reader's snapshot stays valid across the next refresh.
  ASSERT_TRUE((*scene)->Observe(sphere.Render(View(1), 8)).ok());
  EXPECT_NE((*scene)->ray_scene(), first);
  geometry::RayHits hits;
  first->CastCamera(*CameraIntrinsics::RealSenseD435().Downsampled(16), View(0), &hits);
  size_t n_hit = 0;
  for (size_t i = 0; i < hits.size(); ++i) n_hit += hits.hit(i);
  EXPECT_GT(n_hit, hits.size() / 2);

  // Export: graspness colours and the raw property, readable as PLY.
  const TriangleMesh m = (*scene)->ExportMesh(MeshColoring::kGraspness);
  ASSERT_NE(m.FindScalar("graspness"), nullptr);
  const std::string dir = ::ngf::testing::MakeTempDir();
  ASSERT_TRUE((*scene)->ExportMeshPly(dir + "/mesh.ply").ok());
  auto back = io::ReadPly(dir + "/mesh.ply");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->num_faces(), m.num_faces());
  ASSERT_NE(back->FindScalar("graspness"), nullptr);
  EXPECT_EQ(*back->FindScalar("graspness"), *m.FindScalar("graspness"));
  EXPECT_TRUE(back->colors == m.colors);

  const SceneMemory mem = (*scene)->memory();
  EXPECT_GT(mem.planes, 0);
  EXPECT_GT(mem.keyframes, 0);
  EXPECT_GT(mem.mesh, 0);
}

TEST(SceneTest, RenderUsesTheMeshAndDownsamples) {
  auto scene = Scene::Create(SmallConfig(), std::make_shared<LabelModel>());
  ASSERT_TRUE(scene.ok());
  SphereScene sphere;
  const RgbdFrame f = sphere.Render(View(0), 8);
  ASSERT_TRUE((*scene)->Observe(f).ok());
  auto view = (*scene)->Render(*CameraIntrinsics::RealSenseD435().Downsampled(4), View(0), 2);
  ASSERT_TRUE(view.ok()) << view.status();
  EXPECT_EQ(view->depth_m.width(), f.depth_m.width());
  EXPECT_EQ(view->depth_m.height(), f.depth_m.height());
  // Rendered depth follows the measured depth on the sphere.
  double err = 0;
  int n = 0;
  for (int v = 0; v < f.depth_m.height(); ++v) {
    for (int u = 0; u < f.depth_m.width(); ++u) {
      if (f.label.at(u, v) != 1) continue;
      err += std::abs(view->depth_m.at(u, v) - f.depth_m.at(u, v));
      ++n;
    }
  }
  ASSERT_GT(n, 50);
  EXPECT_LT(err / n, 0.02);
  EXPECT_FALSE((*scene)->Render(f.intrinsics, View(0), 0).ok());
  SE3 bad = View(0);
  bad.t().x() = std::nan("");
  auto nan_pose = (*scene)->Render(f.intrinsics, bad, 1);
  ASSERT_FALSE(nan_pose.ok());
  EXPECT_NE(nan_pose.status().message().find("T_W_C"), std::string::npos) << nan_pose.status();
}

TEST(SceneTest, BadFramesAreRejectedAndLeaveTheSceneUnchanged) {
  auto scene = Scene::Create(SmallConfig(), std::make_shared<LabelModel>());
  ASSERT_TRUE(scene.ok());
  SphereScene sphere;
  const RgbdFrame good = sphere.Render(View(0), 8);
  ASSERT_TRUE((*scene)->Observe(good).ok());
  const std::string dir = ::ngf::testing::MakeTempDir();
  ASSERT_TRUE((*scene)->Save(dir + "/before.ngfscene").ok());
  const auto mesh_before = (*scene)->mesh();

  RgbdFrame nan_depth = good;
  nan_depth.depth_m.at(3, 4) = std::nanf("");
  auto a = (*scene)->Observe(nan_depth);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("non-finite"), std::string::npos) << a.status();
  RgbdFrame small = good;
  small.intrinsics.width = 17;
  auto b = (*scene)->Observe(small);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("17"), std::string::npos) << b.status();
  RgbdFrame no_label = good;  // the model needs labels: its error is passed on
  no_label.label = LabelImage();
  auto c = (*scene)->Observe(no_label);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("label-model"), std::string::npos) << c.status();

  EXPECT_EQ((*scene)->num_views(), 1);
  EXPECT_EQ((*scene)->mesh(), mesh_before);
  ASSERT_TRUE((*scene)->Save(dir + "/after.ngfscene").ok());
  EXPECT_EQ(ReadAll(dir + "/before.ngfscene"), ReadAll(dir + "/after.ngfscene"));
  // And it still works.
  EXPECT_TRUE((*scene)->Observe(sphere.Render(View(1), 8)).ok());
}

TEST(SceneTest, SaveLoadIsBitExactAndTrainingContinuesIdentically) {
  auto model = std::make_shared<LabelModel>();
  auto scene = TwoViewScene(model);
  ASSERT_TRUE(scene.ok()) << scene.status();
  const std::string dir = ::ngf::testing::MakeTempDir();
  const std::string path = dir + "/a.ngfscene";
  ASSERT_TRUE((*scene)->Save(path).ok());
  auto loaded = Scene::Load(path, model);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ((*loaded)->num_views(), 2);
  EXPECT_TRUE(SameField((*scene)->mapper().field(), (*loaded)->mapper().field()));
  for (int k = 0; k < 2; ++k) {  // the keyframes (PNG in the file) come back exactly
    const mapping::Keyframe& a = (*scene)->mapper().keyframes()[k];
    const mapping::Keyframe& b = (*loaded)->mapper().keyframes()[k];
    EXPECT_TRUE(a.depth_q == b.depth_q && a.rgb == b.rgb && a.graspness_q == b.graspness_q) << k;
    EXPECT_EQ(a.T_W_C.matrix(), b.T_W_C.matrix());
  }
  // Save again: the same bytes.
  ASSERT_TRUE((*loaded)->Save(dir + "/b.ngfscene").ok());
  EXPECT_EQ(ReadAll(path), ReadAll(dir + "/b.ngfscene"));
  // The re-extracted mesh is the same.
  const TriangleMesh m0 = (*scene)->ExportMesh(), m1 = (*loaded)->ExportMesh();
  EXPECT_TRUE(m0.vertices == m1.vertices);
  EXPECT_TRUE(m0.faces == m1.faces);
  // One more view on both: identical losses and parameters.
  const RgbdFrame next = SphereScene().Render(View(2), 8);
  auto s0 = (*scene)->Observe(next);
  auto s1 = (*loaded)->Observe(next);
  ASSERT_TRUE(s0.ok() && s1.ok());
  EXPECT_EQ(s0->mapping.phase_a.last_loss, s1->mapping.phase_a.last_loss);
  EXPECT_EQ(s0->mapping.phase_b.last_loss, s1->mapping.phase_b.last_loss);
  EXPECT_EQ(s0->mapping.window_size, s1->mapping.window_size);
  EXPECT_TRUE(SameField((*scene)->mapper().field(), (*loaded)->mapper().field()));
}

// Serialize keeps the keyframes' PNGs between snapshots, and a keyframe whose images changed is
// encoded again (the cache is checked against the images, not trusted by index).
TEST(SceneTest, SnapshotsReencodeOnlyKeyframesThatChanged) {
  auto model = std::make_shared<LabelModel>();
  auto scene = TwoViewScene(model);
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_EQ((*scene)->memory().encoded_png, 0);
  auto a = (*scene)->Serialize();
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(*(*scene)->Serialize(), *a);
  const int64_t png_bytes = (*scene)->memory().encoded_png;  // counted in the scene's memory
  EXPECT_GT(png_bytes, 0);
  EXPECT_LT(png_bytes, static_cast<int64_t>(a->size()));
  std::vector<mapping::Keyframe> keyframes = (*scene)->mapper().keyframes();
  keyframes[0].depth_q.at(3, 2) ^= 1;
  (*scene)->mutable_mapper().RestoreKeyframes(keyframes);
  auto b = (*scene)->Serialize();
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_NE(*b, *a);
  auto parsed = Scene::Parse(*b, "b.ngfscene", model);
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ((*parsed)->mapper().keyframes()[0].depth_q, keyframes[0].depth_q);

  // A corrupt keyframe PNG is DataLoss naming the keyframe and the image.
  std::string bad = *b;
  const size_t png = bad.find("IHDR");
  ASSERT_NE(png, std::string::npos);
  bad[png + 30] ^= 0x5A;  // inside the first image's compressed data
  auto corrupt = Scene::Parse(bad, "bad.ngfscene", model);
  ASSERT_FALSE(corrupt.ok());
  EXPECT_EQ(corrupt.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(corrupt.status().message().find("keyframe 0 depth"), std::string::npos)
      << corrupt.status();
}

// A snapshot captured under the scene's lock encodes later to the state of the moment of the
// capture, whatever the scene does meanwhile (another Observe, its destruction), and the PNGs it
// encodes are the scene's cache for the next capture.
TEST(SceneTest, ACaptureEncodesTheStateOfItsMoment) {
  auto model = std::make_shared<LabelModel>();
  auto scene = TwoViewScene(model);
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto first = (*scene)->Capture();
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->keyframes_to_encode(), 2);
  auto bytes = first->Encode();
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  auto again = (*scene)->Capture();
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->keyframes_to_encode(), 0);  // both PNGs cached by the first Encode
  ASSERT_TRUE((*scene)->Observe(SphereScene().Render(View(2), 8)).ok());
  auto third = (*scene)->Capture();
  ASSERT_TRUE(third.ok());
  EXPECT_EQ(third->keyframes_to_encode(), 1);
  scene->reset();  // the snapshots outlive the scene
  EXPECT_EQ(*again->Encode(), *bytes);
  auto parsed = Scene::Parse(*third->Encode(), "third.ngfscene", model);
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ((*parsed)->num_views(), 3);
}

// Every non-default mapper setting comes back from the file.
TEST(SceneTest, SaveLoadKeepsNonDefaultMapperSettings) {
  SceneConfig c = SmallConfig();
  c.mapper.first_view_iterations = 5;
  c.mapper.spacing_aware_alpha = false;
  c.mapper.geometry_backward_skip = 0.1f;
  c.mapper.release_scratch = false;
  c.mapper.head_weight_threshold = 0.0f;
  c.mapper.weights.sdf_center = 300.0f;
  auto scene = Scene::Create(c, nullptr);
  ASSERT_TRUE(scene.ok());
  SphereScene sphere;
  ASSERT_TRUE((*scene)->Observe(sphere.Render(View(0), 8)).ok());
  const std::string path = ::ngf::testing::MakeTempDir() + "/c.ngfscene";
  ASSERT_TRUE((*scene)->Save(path).ok());
  auto loaded = Scene::Load(path, nullptr);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  const mapping::MapperConfig& m = (*loaded)->config().mapper;
  EXPECT_FALSE(m.spacing_aware_alpha);
  EXPECT_EQ(m.geometry_backward_skip, 0.1f);
  EXPECT_FALSE(m.release_scratch);
  EXPECT_EQ(m.head_weight_threshold, 0.0f);
  EXPECT_EQ(m.weights.sdf_center, 300.0f);
  EXPECT_EQ(m.first_view_iterations, 5);
}

TEST(SceneTest, LoadRejectsBadFiles) {
  auto model = std::make_shared<LabelModel>();
  auto scene = Scene::Create(SmallConfig(), model);
  ASSERT_TRUE(scene.ok());
  SphereScene sphere;
  ASSERT_TRUE((*scene)->Observe(sphere.Render(View(0), 8)).ok());
  const std::string dir = ::ngf::testing::MakeTempDir();
  const std::string path = dir + "/s.ngfscene";
  ASSERT_TRUE((*scene)->Save(path).ok());
  const std::string bytes = ReadAll(path);

  auto missing = Scene::Load(dir + "/nope.ngfscene", model);
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  // Truncated in the middle of the keyframe.
  {
    ::ngf::testing::WriteFileBytes(dir + "/cut.ngfscene", bytes.substr(0, 400));
    auto cut = Scene::Load(dir + "/cut.ngfscene", model);
    ASSERT_FALSE(cut.ok());
    EXPECT_EQ(cut.status().code(), absl::StatusCode::kDataLoss);
    EXPECT_NE(cut.status().message().find("keyframe 0"), std::string::npos) << cut.status();
    EXPECT_NE(cut.status().message().find("cut.ngfscene"), std::string::npos);
  }
  {
    std::string bad = bytes;
    bad[0] = 'X';
    ::ngf::testing::WriteFileBytes(dir + "/magic.ngfscene", bad);
    auto m = Scene::Load(dir + "/magic.ngfscene", model);
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.status().message().find("magic"), std::string::npos);
  }
  {
    std::string bad = bytes;
    bad[bad.size() - 1] = '?';
    ::ngf::testing::WriteFileBytes(dir + "/end.ngfscene", bad);
    auto m = Scene::Load(dir + "/end.ngfscene", model);
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.status().message().find("end marker"), std::string::npos) << m.status();
  }
  class OtherModel : public LabelModel {
    std::string name() const override { return "other"; }
  };
  auto other = Scene::Load(path, std::make_shared<OtherModel>());
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.status().message().find("label-model"), std::string::npos);
  // No model is fine: the scene loads and renders.
  EXPECT_TRUE(Scene::Load(path, nullptr).ok());
  // From bytes in memory, the same.
  EXPECT_TRUE(Scene::Parse(bytes, "upload", nullptr).ok());
  // A stored config whose planes exceed the loader's limit (fine_res_m 0.005 -> 0.0004: a field
  // of ~10^8 floats) is refused before the field is allocated.
  {
    std::string big = bytes;
    const float fine = 0.005f, tiny = 0.0004f;
    const size_t at = big.find(std::string(reinterpret_cast<const char*>(&fine), 4));
    ASSERT_NE(at, std::string::npos);
    std::memcpy(big.data() + at, &tiny, 4);
    auto m = Scene::Parse(big, "big.ngfscene", nullptr, /*max_plane_bytes=*/uint64_t{64} << 20);
    ASSERT_FALSE(m.ok());
    EXPECT_EQ(m.status().code(), absl::StatusCode::kResourceExhausted);
    EXPECT_NE(m.status().message().find("over the limit of 67108864"), std::string::npos)
        << m.status();
    EXPECT_NE(m.status().message().find("big.ngfscene"), std::string::npos) << m.status();
  }
}

// Found by fuzz/scene_state_fuzzer (UBSan: a config bool loaded from the byte 0x28): a stored
// bool must be 0 or 1, and the error names the field.
TEST(SceneTest, ParseRefusesABoolByteOtherThanZeroOrOne) {
  SceneConfig c = SmallConfig();
  std::string files[2];
  const std::string dir = ::ngf::testing::MakeTempDir();
  for (int i = 0; i < 2; ++i) {
    c.surface_guided = i == 0;
    auto scene = Scene::Create(c, nullptr);
    ASSERT_TRUE(scene.ok()) << scene.status();
    ASSERT_TRUE((*scene)->Save(dir + "/s.ngfscene").ok());
    files[i] = ReadAll(dir + "/s.ngfscene");
  }
  ASSERT_EQ(files[0].size(), files[1].size());
  std::vector<size_t> differ;
  for (size_t k = 0; k < files[0].size(); ++k) {
    if (files[0][k] != files[1][k]) differ.push_back(k);
  }
  ASSERT_EQ(differ.size(), 1u);  // the one byte of surface_guided
  EXPECT_TRUE(Scene::Parse(files[0], "good.ngfscene", nullptr).ok());
  std::string bad = files[0];
  bad[differ[0]] = 0x28;
  auto m = Scene::Parse(bad, "bool.ngfscene", nullptr);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(m.status().message().find("config surface_guided is byte 40, not a bool"),
            std::string::npos)
      << m.status();
  EXPECT_NE(m.status().message().find("bool.ngfscene"), std::string::npos) << m.status();
}

// A save that fails half-way (here the file-size limit) says why and keeps the old state file.
TEST(SceneTest, AFailedSaveNamesTheReasonAndKeepsTheOldFile) {
  auto scene = Scene::Create(SmallConfig(), nullptr);
  ASSERT_TRUE(scene.ok()) << scene.status();
  const std::string dir = ::ngf::testing::MakeTempDir();
  const std::string path = dir + "/s.ngfscene";
  ASSERT_TRUE((*scene)->Save(path).ok());
  const std::string before = ReadAll(path);
  struct rlimit saved;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const absl::Status st = (*scene)->Save(path);
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find(path), std::string::npos) << st;
  EXPECT_NE(st.message().find(std::strerror(EFBIG)), std::string::npos) << st;
  EXPECT_EQ(ReadAll(path), before);
  size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) entries += e.exists();
  EXPECT_EQ(entries, 1u);  // no temporary left
}

TEST(SceneTest, CreateRejectsBadConfig) {
  SceneConfig c = SmallConfig();
  c.mesh.voxel_size_m = 0;
  auto s = Scene::Create(c, nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("voxel_size_m"), std::string::npos);
}

}  // namespace
}  // namespace ngf::scene

namespace ngf::scene {
namespace {

// Render without a measured depth samples around the mesh hit (Embree
// surface-guided sampling): the same image as rendering with the mesh's own
// depth as the guide.
TEST(SceneTest, SurfaceGuidedRenderEqualsRenderGuidedByTheMeshDepth) {
  auto scene = Scene::Create(SmallConfig(), std::make_shared<LabelModel>());
  ASSERT_TRUE(scene.ok());
  SphereScene sphere;
  ASSERT_TRUE((*scene)->Observe(sphere.Render(View(0), 8)).ok());
  const CameraIntrinsics K = *CameraIntrinsics::RealSenseD435().Downsampled(16);
  const SE3 pose = View(1);
  auto guided = (*scene)->mapper().Render(K, pose);
  ASSERT_TRUE(guided.ok());
  geometry::RayHits hits;
  (*scene)->ray_scene()->CastCamera(K, pose, &hits);
  DepthImage mesh_depth(K.width, K.height, 1, 0.0f);
  size_t n_hit = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (hits.hit(i)) {
      mesh_depth.data()[i] = hits.t[i];
      ++n_hit;
    }
  }
  ASSERT_GT(n_hit, hits.size() / 4);
  auto explicit_guide = (*scene)->mapper().Render(K, pose, &mesh_depth);
  ASSERT_TRUE(explicit_guide.ok());
  EXPECT_TRUE(guided->depth_m == explicit_guide->depth_m);
  EXPECT_TRUE(guided->graspness == explicit_guide->graspness);
  // Without the guide mesh the sampling differs (importance sampling).
  (*scene)->mutable_mapper().set_surface_guide(nullptr);
  auto unguided = (*scene)->mapper().Render(K, pose);
  ASSERT_TRUE(unguided.ok());
  EXPECT_FALSE(unguided->depth_m == guided->depth_m);
}

}  // namespace
}  // namespace ngf::scene
