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

}  // namespace
}  // namespace ngf::eval
