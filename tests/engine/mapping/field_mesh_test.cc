#include "ngf/mapping/field_mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ngf/mapping/mapper.h"
#include "testing/sphere_scene.h"

namespace ngf::mapping {
namespace {

using ::ngf::testing::SphereScene;

// One mapper trained on three views of the sphere, with graspness 0.8 on the
// sphere and 0 on the table; shared by the tests (training takes seconds).
class FieldMeshTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    MapperConfig c;
    c.field.bounds_W = Bounds3f(Vec3f(-0.15f, -0.15f, -0.01f), Vec3f(0.15f, 0.15f, 0.15f));
    c.first_view_iterations = 100;
    c.iterations_per_phase = 50;
    c.seed = 5;
    c.num_slots = 2;
    mapper_ = Mapper::Create(c)->release();
    SphereScene scene;
    for (int k = 0; k < 3; ++k) {
      const double a = k * 2 * M_PI / 3 + 0.2;
      RgbdFrame f = scene.Render(
          LookAt(Vec3d(0.25 * std::cos(a), 0.25 * std::sin(a), 0.25), Vec3d(0, 0, 0.03)), 8);
      FloatImage target(f.depth_m.width(), f.depth_m.height(), 1, 0.0f);
      for (size_t i = 0; i < target.num_pixels(); ++i)
        target.data()[i] = f.label.data()[i] == 1 ? 0.8f : 0.0f;
      ASSERT_TRUE(mapper_->Observe(f, target).ok());
    }
  }
  static void TearDownTestSuite() { delete mapper_; }
  static Mapper* mapper_;
};
Mapper* FieldMeshTest::mapper_ = nullptr;

TEST_F(FieldMeshTest, MeshLiesOnTheSurfaceWithGraspness) {
  FieldMeshStats st;
  auto mesh = ExtractFieldMesh(mapper_->field(), mapper_->keyframes(), {}, &st);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_TRUE(mesh->Validate().ok());
  ASSERT_GT(mesh->num_faces(), 1000u);
  EXPECT_EQ(st.faces, static_cast<int64_t>(mesh->num_faces()));
  EXPECT_EQ(mesh->colors.size(), mesh->num_vertices());
  EXPECT_EQ(mesh->normals.size(), mesh->num_vertices());
  const std::vector<float>* g = mesh->FindScalar(kGraspnessProperty);
  ASSERT_NE(g, nullptr);
  // Accuracy on the part the cameras saw well: the sphere's upper half and
  // the table around it.
  double err = 0, g_sphere = 0, g_table = 0;
  int n = 0, n_sphere = 0, n_table = 0;
  for (size_t i = 0; i < mesh->num_vertices(); ++i) {
    const Vec3f& p = mesh->vertices[i];
    if (p.head<2>().norm() > 0.1f) continue;
    const float sphere = (p - Vec3f(0, 0, SphereScene::kRadius)).norm() - SphereScene::kRadius;
    if (p.z() > 0.045f) {
      err += std::abs(sphere);
      ++n;
    }
    if (std::abs(sphere) < 0.005f && p.z() > 0.04f) {
      g_sphere += (*g)[i];
      ++n_sphere;
    } else if (std::abs(p.z()) < 0.005f && p.head<2>().norm() > 0.06f) {
      g_table += (*g)[i];
      ++n_table;
    }
  }
  ASSERT_GT(n, 100);
  ASSERT_GT(n_sphere, 100);
  ASSERT_GT(n_table, 100);
  std::cout << "sphere-cap vertex error " << 1000 * err / n << " mm; graspness sphere "
            << g_sphere / n_sphere << " table " << g_table / n_table << "\n";
  EXPECT_LT(err / n, 0.006);
  EXPECT_GT(g_sphere / n_sphere, 0.5);
  EXPECT_LT(g_table / n_table, 0.2);
}

TEST_F(FieldMeshTest, CullingKeepsOnlyObservedFaces) {
  FieldMeshConfig all;
  all.cull_unobserved = false;
  FieldMeshStats st_all, st_cull;
  // One camera 20 cm above the sphere looking down sees only the middle of
  // the 30 cm box.
  std::vector<Keyframe> top = {mapper_->keyframes()[0]};
  top[0].T_W_C = LookAt(Vec3d(0, 0, 0.2), Vec3d(0, 0, 0), Vec3d::UnitY());
  auto full = ExtractFieldMesh(mapper_->field(), top, all, &st_all);
  auto culled = ExtractFieldMesh(mapper_->field(), top, {}, &st_cull);
  ASSERT_TRUE(full.ok() && culled.ok());
  EXPECT_EQ(st_all.culled_faces, 0);
  EXPECT_GT(st_cull.culled_faces, 0);
  EXPECT_EQ(culled->num_faces() + st_cull.culled_faces, full->num_faces());
  // Every kept vertex projects into some keyframe.
  for (size_t i = 0; i < culled->num_vertices(); i += 7) {
    bool seen = false;
    for (const Keyframe& kf : top) {
      Vec2d uv;
      const Vec3d p_C = kf.T_W_C.inverse() * culled->vertices[i].cast<double>();
      if (kf.intrinsics.Project(p_C, &uv) && uv.x() >= -0.5 && uv.x() < kf.intrinsics.width - 0.5 &&
          uv.y() >= -0.5 && uv.y() < kf.intrinsics.height - 0.5) {
        seen = true;
      }
    }
    ASSERT_TRUE(seen) << "vertex " << i;
  }
  // Without keyframes nothing is culled.
  auto none = ExtractFieldMesh(mapper_->field(), {}, {}, nullptr);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->num_faces(), full->num_faces());
}

// The near-surface extraction on the trained field equals dense marching
// cubes on it: the learned TSDF stays within the band's Lipschitz bound.
TEST_F(FieldMeshTest, NearSurfaceEqualsDenseOnTheTrainedField) {
  FieldMeshConfig cfg;
  cfg.cull_unobserved = false;
  auto fast = ExtractFieldMesh(mapper_->field(), {}, cfg, nullptr);
  ASSERT_TRUE(fast.ok());
  const field::NeuralGraspnessField& f = mapper_->field();
  const field::FoldedBranch geometry = field::FoldedBranch::Fold(f, field::kGeometryBranch);
  auto dense = geometry::MarchingCubesDense(FieldTsdfFn(geometry), f.bounds_W(), cfg.voxel_size_m);
  ASSERT_TRUE(dense.ok());
  ASSERT_EQ(dense->num_vertices(), fast->num_vertices());
  ASSERT_EQ(dense->num_faces(), fast->num_faces());
  auto key = [](const Vec3f& a, const Vec3f& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::vector<Vec3f> a = dense->vertices, b = fast->vertices;
  std::sort(a.begin(), a.end(), key);
  std::sort(b.begin(), b.end(), key);
  EXPECT_TRUE(a == b);
}

TEST(GraspnessColorTest, MapsTheRangeAndRejectsMissingProperty) {
  const Rgb8 lo = GraspnessColor(0.0f), hi = GraspnessColor(1.0f);
  EXPECT_GT(lo.b, lo.r);
  EXPECT_GT(hi.r, hi.b);
  EXPECT_EQ(GraspnessColor(-3.0f), lo);
  EXPECT_EQ(GraspnessColor(7.0f), hi);
  EXPECT_EQ(GraspnessColor(std::nanf("")), (Rgb8{128, 128, 128}));
  TriangleMesh m;
  m.vertices = {Vec3f::Zero()};
  auto bad = ColorByGraspness(m);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("graspness"), std::string::npos);
  m.vertex_scalars.emplace_back(kGraspnessProperty, std::vector<float>{1.0f});
  auto ok = ColorByGraspness(m);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok->colors[0], hi);
}

TEST(FieldMeshConfigTest, RejectsBadValues) {
  FieldMeshConfig c;
  c.voxel_size_m = -1;
  EXPECT_NE(c.Validate().message().find("voxel_size_m"), std::string::npos);
  c = FieldMeshConfig();
  c.coarse_factor = 40;
  EXPECT_NE(c.Validate().message().find("coarse_factor"), std::string::npos);
}

}  // namespace
}  // namespace ngf::mapping
