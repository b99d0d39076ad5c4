#include "ngf/eval/mapping_quality.h"

#include <gtest/gtest.h>

#include "ngf/geometry/mesh_ops.h"

namespace ngf::eval {
namespace {

TEST(MappingQualityTest, ViewErrorsAndConstantBaseline) {
  RgbdFrame truth;
  truth.depth_m = DepthImage(4, 1, 1, 0.5f);
  truth.depth_m.at(3, 0) = 0;  // no depth: ignored
  truth.label = LabelImage(4, 1, 1, 1);
  truth.label.at(0, 0) = 0;  // table pixel: not in the depth error
  mapping::RenderedView r;
  r.depth_m = DepthImage(4, 1, 1, 0.5f);
  r.depth_m.at(1, 0) = 0.51f;
  r.graspness = FloatImage(4, 1, 1, 0.0f);
  FloatImage target(4, 1, 1, 0.0f);
  target.at(2, 0) = 0.9f;
  auto q = CompareView(r, truth, target);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->object_pixels, 2);
  EXPECT_EQ(q->interior_pixels, 0);  // a 4x1 image has no pixel with 8 neighbours
  EXPECT_NEAR(q->depth_l1_m(), 0.005, 1e-6);
  EXPECT_EQ(q->grasp_pixels, 3);
  EXPECT_NEAR(q->graspness_mae(), 0.3, 1e-6);
  EXPECT_NEAR(q->constant_mae(), 0.3, 1e-6);  // median 0
  ViewQuality sum = *q;
  sum.Add(*q);
  EXPECT_EQ(sum.object_pixels, 4);
  EXPECT_NEAR(sum.depth_l1_m(), 0.005, 1e-6);
  r.depth_m = DepthImage(3, 1, 1, 0.5f);
  EXPECT_FALSE(CompareView(r, truth, target).ok());
}

TEST(MappingQualityTest, MeshAgainstItselfAndAShiftedCopy) {
  const TriangleMesh box = geometry::MakeBox(Vec3f(-0.05f, -0.05f, 0), Vec3f(0.05f, 0.05f, 0.1f));
  auto scene = *geometry::RayScene::FromMesh(std::make_shared<const TriangleMesh>(box));
  Rng rng(1);
  auto same = CompareMeshes(box, *scene, box, 2000, &rng);
  ASSERT_TRUE(same.ok());
  EXPECT_LT(same->accuracy_mean_m, 1e-5);
  EXPECT_LT(same->completion_mean_m, 1e-5);
  EXPECT_EQ(same->completion_ratio_5mm, 1.0);
  const TriangleMesh bigger =
      geometry::MakeBox(Vec3f(-0.06f, -0.06f, -0.01f), Vec3f(0.06f, 0.06f, 0.11f));
  auto off = CompareMeshes(bigger, *scene, box, 2000, &rng);
  ASSERT_TRUE(off.ok());
  EXPECT_NEAR(off->accuracy_mean_m, 0.01, 1e-3);
  EXPECT_NEAR(off->completion_mean_m, 0.01, 1e-3);
  EXPECT_EQ(off->accuracy_ratio_5mm, 0.0);
  EXPECT_FALSE(CompareMeshes(TriangleMesh(), *scene, box, 10, &rng).ok());
}

// A camera on +x looking at a box: it sees the +x face only; a second box in
// front of the lower half of that face hides it; a mesh of just the +x face
// completes everything the camera saw and only that.
TEST(MappingQualityTest, VisibleCompletionCountsWhatTheCamerasSaw) {
  const TriangleMesh box = geometry::MakeBox(Vec3f(-0.05f, -0.05f, 0), Vec3f(0.05f, 0.05f, 0.1f));
  const TriangleMesh blocker =
      geometry::MakeBox(Vec3f(0.1f, -0.2f, -0.1f), Vec3f(0.12f, 0.2f, 0.05f));
  const TriangleMesh both = geometry::Merge({&box, &blocker});
  auto scene = *geometry::RayScene::FromMesh(std::make_shared<const TriangleMesh>(both));
  ObservingCamera cam;
  cam.intrinsics = CameraIntrinsics::RealSenseD435();
  cam.T_W_C = LookAt(Vec3d(0.5, 0, 0.05), Vec3d(0, 0, 0.05));
  const std::vector<Vec3f> p = {Vec3f(0.05f, 0, 0.08f), Vec3f(0.05f, 0, 0.02f),
                                Vec3f(-0.05f, 0, 0.08f), Vec3f(0, 0.05f, 0.08f)};
  const std::vector<Vec3f> n = {Vec3f::UnitX(), Vec3f::UnitX(), -Vec3f::UnitX(), Vec3f::UnitY()};
  const std::vector<bool> seen = VisibleFromCameras(p, n, *scene, {&cam, 1});
  EXPECT_EQ(seen, (std::vector<bool>{true, false, false, false}));
  EXPECT_EQ(VisibleFromCameras(p, n, *scene, {}), std::vector<bool>(4, false));

  TriangleMesh face;  // the box's +x face
  face.vertices = {Vec3f(0.05f, -0.05f, 0), Vec3f(0.05f, 0.05f, 0), Vec3f(0.05f, 0.05f, 0.1f),
                   Vec3f(0.05f, -0.05f, 0.1f)};
  face.faces = {{0, 1, 2}, {0, 2, 3}};
  auto box_scene = *geometry::RayScene::FromMesh(std::make_shared<const TriangleMesh>(box));
  Rng rng(2);
  auto q = CompareMeshes(face, *box_scene, box, 4000, &rng, {&cam, 1});
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_GT(q->visible_samples, 0);
  EXPECT_LT(q->visible_samples, q->samples / 4);  // at most the +x face: < ¼ of the area
  EXPECT_LT(q->visible_completion_mean_m, 1e-5);
  EXPECT_GT(q->completion_mean_m, 0.02);
  // The face is all visible and on the true surface.
  EXPECT_EQ(q->visible_accuracy_samples, q->samples);
  EXPECT_LT(q->visible_accuracy_mean_m, 1e-5);
}

// A box resting on the table: its bottom face rests on the table top, the
// rest is free; a reconstruction that is the box without its bottom face
// completes all of the free surface.
TEST(MappingQualityTest, FacesOnTheTableAreNotFreeSurface) {
  const TriangleMesh box = geometry::MakeBox(Vec3f(-0.05f, -0.05f, 0), Vec3f(0.05f, 0.05f, 0.1f));
  const TriangleMesh table = geometry::MakeBox(Vec3f(-0.3f, -0.3f, -0.02f), Vec3f(0.3f, 0.3f, 0));
  const std::vector<Vec3f> p = {Vec3f(0, 0, 0.0005f), Vec3f(0.02f, 0.01f, 0.1f),
                                Vec3f(0.05f, 0, 0.0005f), Vec3f(0.0f, 0.0f, 0.002f)};
  const std::vector<Vec3f> n = {-Vec3f::UnitZ(), Vec3f::UnitZ(), Vec3f::UnitX(), -Vec3f::UnitZ()};
  EXPECT_EQ(OnTable(p, n), (std::vector<bool>{true, false, false, false}));
  EXPECT_EQ(OnTable(p, n, 0.0f, 0.0025f), (std::vector<bool>{true, false, false, true}));
  EXPECT_EQ(OnTable(p, n, 0.002f), (std::vector<bool>{false, false, false, true}));  // raised top

  TriangleMesh open = box;  // the box without its two bottom triangles
  std::vector<Triangle> kept;
  for (const Triangle& f : open.faces) {
    if (!(open.vertices[f[0]].z() == 0 && open.vertices[f[1]].z() == 0 &&
          open.vertices[f[2]].z() == 0)) {
      kept.push_back(f);
    }
  }
  ASSERT_EQ(kept.size(), open.faces.size() - 2);
  open.faces = kept;
  auto truth = *geometry::RayScene::FromMesh(
      std::make_shared<const TriangleMesh>(geometry::Merge({&box, &table})));
  ASSERT_NE(table.num_faces(), 0u);
  Rng rng(3);
  auto q = CompareMeshes(open, *truth, box, 6000, &rng);
  ASSERT_TRUE(q.ok()) << q.status();
  // The bottom is 1/5 of the area, its samples up to 5 cm from the open box.
  EXPECT_NEAR(static_cast<double>(q->free_samples) / q->samples, 0.8, 0.03);
  EXPECT_GT(q->completion_mean_m, 0.002);
  EXPECT_LT(q->free_completion_mean_m, 1e-5);
}

}  // namespace
}  // namespace ngf::eval
