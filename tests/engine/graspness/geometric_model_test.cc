#include "ngf/graspness/geometric_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "ngf/core/se3.h"

namespace ngf::graspness {
namespace {

// A camera 0.5 m above the table looking straight down, and a box of `box_height_m` whose top
// covers the pixels [u0, u1) × [v0, v1): depth 0.5 m on the table, 0.5 − height on the box.
RgbdFrame TableWithBox(double box_height_m, int u0 = 24, int u1 = 40, int v0 = 16, int v1 = 32) {
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics{64, 48, 60.0, 60.0, 31.5, 23.5};
  f.T_W_C = LookAt(Vec3d(0, 0, 0.5), Vec3d(0, 0, 0), Vec3d::UnitY());
  f.depth_m = DepthImage(64, 48, 1, 0.5f);
  for (int v = v0; v < v1; ++v) {
    for (int u = u0; u < u1; ++u) f.depth_m.at(u, v) = static_cast<float>(0.5 - box_height_m);
  }
  return f;
}

TEST(GeometricGraspnessTest, TableIsZeroBoxTopIsOneAndRimsAreEdges) {
  auto model = GeometricGraspnessModel::Create();
  ASSERT_TRUE(model.ok()) << model.status();
  const RgbdFrame f = TableWithBox(0.05);
  auto g = (*model)->Predict(f);
  ASSERT_TRUE(g.ok()) << g.status();
  ASSERT_EQ(g->width(), 64);
  ASSERT_EQ(g->height(), 48);
  EXPECT_EQ(g->at(5, 5), 0.0f);            // table
  EXPECT_EQ(g->at(60, 44), 0.0f);          // table, image corner
  EXPECT_NEAR(g->at(32, 24), 1.0f, 1e-5);  // flat box top, high above the table
  EXPECT_NEAR(g->at(24, 24), 0.5f, 1e-5);  // on the rim: the support crosses the silhouette
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) {
      ASSERT_GE(g->at(u, v), 0.0f);
      ASSERT_LE(g->at(u, v), 1.0f);
    }
  }
}

TEST(GeometricGraspnessTest, LowObjectsScoreLessAndMissingDepthScoresZero) {
  auto model = GeometricGraspnessModel::Create();
  ASSERT_TRUE(model.ok());
  // 1.25 cm above the table: halfway between min_height_m and full_height_m.
  auto low = (*model)->Predict(TableWithBox(0.0125));
  ASSERT_TRUE(low.ok());
  EXPECT_NEAR(low->at(32, 24), 0.5f, 1e-3);
  // 3 mm: counted as table.
  auto flat = (*model)->Predict(TableWithBox(0.003));
  ASSERT_TRUE(flat.ok());
  EXPECT_EQ(flat->at(32, 24), 0.0f);
  RgbdFrame holes = TableWithBox(0.05);
  holes.depth_m.at(32, 24) = 0;
  auto h = (*model)->Predict(holes);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->at(32, 24), 0.0f);
  EXPECT_LT(h->at(33, 24), 1.0f);  // its neighbour's support lost a point
}

TEST(GeometricGraspnessTest, ACreaseScoresLessThanAFlatTop) {
  auto model = GeometricGraspnessModel::Create();
  ASSERT_TRUE(model.ok());
  // A ridge along v, crest 10 cm above the table, faces at about ±45° (all high enough for the
  // height term to be 1): the pixels on the crest see two normals.
  RgbdFrame f = TableWithBox(0.05);
  for (int v = 16; v < 32; ++v) {
    for (int u = 24; u < 40; ++u) {
      const double x = (u - 31.5) * 0.40 / 60.0;  // metres from the crest at the crest's depth
      f.depth_m.at(u, v) = static_cast<float>(0.40 + std::abs(x));
    }
  }
  auto g = (*model)->Predict(f);
  ASSERT_TRUE(g.ok());
  EXPECT_LT(g->at(32, 24), 0.75f);  // crest
  EXPECT_GT(g->at(36, 24), 0.99f);  // a flat face, 45° to the camera
  EXPECT_LT(g->at(32, 24), g->at(36, 24) - 0.25f);
}

TEST(GeometricGraspnessTest, BadConfigsAndFramesAreRefused) {
  GeometricGraspnessConfig c;
  c.full_height_m = c.min_height_m;
  auto m = GeometricGraspnessModel::Create(c);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("full_height_m"), std::string::npos) << m.status();
  c = {};
  c.edge_score = 1.5;
  m = GeometricGraspnessModel::Create(c);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("edge_score=1.5"), std::string::npos) << m.status();
  c = {};
  c.support_radius_m = std::nan("");
  EXPECT_FALSE(GeometricGraspnessModel::Create(c).ok());

  auto model = GeometricGraspnessModel::Create();
  ASSERT_TRUE(model.ok());
  RgbdFrame f = TableWithBox(0.05);
  f.depth_m.at(3, 4) = -1.0f;
  auto neg = (*model)->Predict(f);
  ASSERT_FALSE(neg.ok());
  EXPECT_NE(neg.status().message().find("pixel (3, 4) is -1"), std::string::npos) << neg.status();
  f = TableWithBox(0.05);
  f.depth_m = DepthImage(32, 24, 1, 0.5f);
  EXPECT_FALSE((*model)->Predict(f).ok());
}

}  // namespace
}  // namespace ngf::graspness
