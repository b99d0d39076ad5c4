#include "ngf/grasp/grasp_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "ngf/geometry/mesh_ops.h"
#include "ngf/grasp/antipodal.h"
#include "ngf/grasp/approach_views.h"

namespace ngf::grasp {
namespace {

// A 5 × 5 × 10 cm box standing on the table (z = 0) at the origin, and optional neighbours.
std::shared_ptr<const TriangleMesh> Boxes(const std::vector<std::pair<Vec3f, Vec3f>>& extra = {}) {
  std::vector<TriangleMesh> parts;
  parts.push_back(geometry::MakeBox(Vec3f(-0.025f, -0.025f, 0), Vec3f(0.025f, 0.025f, 0.1f)));
  for (const auto& [lo, hi] : extra) parts.push_back(geometry::MakeBox(lo, hi));
  std::vector<const TriangleMesh*> ptrs;
  for (const TriangleMesh& m : parts) ptrs.push_back(&m);
  return std::make_shared<TriangleMesh>(geometry::Merge(ptrs));
}

GraspSeed TopSeed() { return GraspSeed{Vec3f(0, 0, 0.1f), Vec3f::UnitZ(), 0.8f, 0}; }

// |cos| of the angle between the closing axis and the box's x (or y) face normal.
double AlignedWith(const Grasp& g, const Vec3d& axis) { return std::abs(g.closing().dot(axis)); }

TEST(GraspDetectorTest, FindsTheAntipodalGraspOnALoneBox) {
  auto det = GraspDetector::Create(Boxes());
  ASSERT_TRUE(det.ok()) << det.status();
  Grasp g;
  ASSERT_TRUE((*det)->DetectAtSeed(TopSeed(), &g));
  // Approach from above, closing across two opposite faces, the opening = 5 cm + the margin.
  EXPECT_LT(g.approach().z(), -0.9);
  EXPECT_GT(std::max(AlignedWith(g, Vec3d::UnitX()), AlignedWith(g, Vec3d::UnitY())),
            std::cos(8.0 * M_PI / 180.0));
  EXPECT_NEAR(g.width, 0.06, 0.006);
  EXPECT_GT(g.score, 0.5);
  EXPECT_LT((g.t - Vec3d(0, 0, 0.1)).norm(), 1e-6);  // at the seed
  EXPECT_FALSE((*det)->Collides(g));
  // Its contacts really are antipodal on the box.
  auto surface = ContactSurface::Create(Boxes());
  ASSERT_TRUE(surface.ok());
  const JawContacts c =
      (*surface)->CloseJaws(g.fingertip_center().cast<float>(), g.closing().cast<float>(), 0.1f);
  ASSERT_TRUE(c.found);
  EXPECT_LE(RequiredFriction(c), 0.2);
}

TEST(GraspDetectorTest, RejectsGraspsIntoANeighbour) {
  // A taller box 5 mm beyond the +x face: a finger outside that face would be inside it.
  const auto mesh = Boxes({{Vec3f(0.03f, -0.05f, 0), Vec3f(0.08f, 0.05f, 0.15f)}});
  auto det = GraspDetector::Create(mesh);
  ASSERT_TRUE(det.ok()) << det.status();
  // The lone box's best kind of grasp, closing along x, now collides.
  Grasp along_x;
  along_x.R = ViewpointToMatrix(Vec3d(0, 0, -1), 0);  // approach −z
  ASSERT_NEAR(AlignedWith(along_x, Vec3d::UnitY()), 1.0, 1e-9);
  along_x.R = along_x.R * Eigen::AngleAxisd(M_PI / 2, Vec3d::UnitX()).toRotationMatrix();
  ASSERT_NEAR(AlignedWith(along_x, Vec3d::UnitX()), 1.0, 1e-9);
  along_x.t = Vec3d(0, 0, 0.1);
  along_x.width = 0.06;
  along_x.depth = 0.02;
  EXPECT_TRUE((*det)->Collides(along_x));
  // The grasp closing along y does not, and it is what the detector picks.
  Grasp along_y = along_x;
  along_y.R = ViewpointToMatrix(Vec3d(0, 0, -1), 0);
  EXPECT_FALSE((*det)->Collides(along_y));
  Grasp g;
  ASSERT_TRUE((*det)->DetectAtSeed(TopSeed(), &g));
  EXPECT_GT(AlignedWith(g, Vec3d::UnitY()), 0.9);
  EXPECT_FALSE((*det)->Collides(g));
}

TEST(GraspDetectorTest, BoxedInOnEverySideGivesNoGrasp) {
  const float gap = 0.004f, lo = 0.025f + gap, hi = lo + 0.05f;
  const auto mesh = Boxes({{Vec3f(lo, -hi, 0), Vec3f(hi, hi, 0.15f)},
                           {Vec3f(-hi, -hi, 0), Vec3f(-lo, hi, 0.15f)},
                           {Vec3f(-lo, lo, 0), Vec3f(lo, hi, 0.15f)},
                           {Vec3f(-lo, -hi, 0), Vec3f(lo, -lo, 0.15f)}});
  auto det = GraspDetector::Create(mesh);
  ASSERT_TRUE(det.ok()) << det.status();
  Grasp g;
  EXPECT_FALSE((*det)->DetectAtSeed(TopSeed(), &g));
}

TEST(GraspDetectorTest, TheTableRejectsFingersBelowIt) {
  auto det = GraspDetector::Create(Boxes());
  ASSERT_TRUE(det.ok());
  // A side grasp low on the box: approach −x at 5 mm height, closing along y.
  Grasp g;
  g.R = ViewpointToMatrix(Vec3d(-1, 0, 0), 0);
  g.t = Vec3d(0.025, 0, 0.005);
  g.width = 0.06;
  g.depth = 0.02;
  EXPECT_TRUE((*det)->Collides(g));  // the fingers are 2 cm tall: 5 mm below the table
  g.t.z() = 0.05;
  EXPECT_FALSE((*det)->Collides(g));
  // No detected grasp on a low seed reaches below the table.
  Grasp low;
  if ((*det)->DetectAtSeed(GraspSeed{Vec3f(0.025f, 0, 0.004f), Vec3f::UnitX(), 0.5f, 0}, &low)) {
    EXPECT_FALSE((*det)->Collides(low));
  }
}

TEST(GraspDetectorTest, DetectRunsNmsAndEveryGraspIsFree) {
  const auto mesh = Boxes({{Vec3f(0.1f, -0.03f, 0), Vec3f(0.14f, 0.03f, 0.08f)}});
  auto det = GraspDetector::Create(mesh);
  ASSERT_TRUE(det.ok());
  std::vector<GraspSeed> seeds;
  for (int i = -2; i <= 2; ++i) {
    seeds.push_back({Vec3f(0.005f * i, 0, 0.1f), Vec3f::UnitZ(), 0.5f + 0.1f * i, 0});
    seeds.push_back({Vec3f(0.12f, 0.005f * i, 0.08f), Vec3f::UnitZ(), 0.5f, 1});
  }
  DetectStats stats;
  const GraspGroup grasps = (*det)->Detect(seeds, &stats);
  EXPECT_EQ(stats.seeds, 10);
  EXPECT_GT(stats.candidates, 0);
  EXPECT_EQ(stats.grasps, static_cast<int>(grasps.size()));
  // Seeds 5 mm apart with similar grasps collapse under the 3 cm / 30° NMS.
  EXPECT_EQ(stats.grasps_before_nms, 10);
  EXPECT_LT(grasps.size(), 10u);
  GraspDetectorConfig no_nms;
  no_nms.apply_nms = false;
  auto all = GraspDetector::Create(mesh, no_nms);
  ASSERT_TRUE(all.ok());
  const GraspGroup before = (*all)->Detect(seeds);
  EXPECT_EQ(before.size(), 10u);
  EXPECT_EQ(PoseNms(before), grasps);
  bool on_first = false, on_second = false;
  for (const Grasp& g : grasps) (g.t.x() < 0.05 ? on_first : on_second) = true;
  EXPECT_TRUE(on_first && on_second);
  for (size_t i = 0; i < grasps.size(); ++i) {
    EXPECT_FALSE((*det)->Collides(grasps[i]));
    if (i > 0) {
      EXPECT_GE(grasps[i - 1].score, grasps[i].score);
    }
  }
}

TEST(GraspDetectorTest, NoSeedsGiveAnEmptyGroup) {
  auto det = GraspDetector::Create(Boxes());
  ASSERT_TRUE(det.ok());
  DetectStats stats;
  EXPECT_TRUE((*det)->Detect({}, &stats).empty());
  EXPECT_EQ(stats.seeds, 0);
  // A mesh whose graspness is below the threshold everywhere has no seeds at all.
  TriangleMesh m = *Boxes();
  m.vertex_scalars.emplace_back("graspness", std::vector<float>(m.num_vertices(), 0.05f));
  auto seeds = SampleGraspSeeds(m);
  ASSERT_TRUE(seeds.ok());
  EXPECT_TRUE((*det)->Detect(*seeds).empty());
}

// The finger-pad re-scoring changes nothing on a box's flat faces (the three closing lines see
// the same faces), and its offset must stay within the finger.
TEST(GraspDetectorTest, RobustFrictionKeepsFlatFacesAndIsChecked) {
  GraspDetectorConfig line, pads;
  line.robust_offset_m = 0;
  pads.robust_offset_m = 0.006;
  auto box_line = GraspDetector::Create(Boxes(), line);
  auto box_pads = GraspDetector::Create(Boxes(), pads);
  ASSERT_TRUE(box_line.ok() && box_pads.ok());
  Grasp ga, gb;
  ASSERT_TRUE((*box_line)->DetectAtSeed(TopSeed(), &ga));
  ASSERT_TRUE((*box_pads)->DetectAtSeed(TopSeed(), &gb));
  EXPECT_NEAR(gb.score, ga.score, 1e-6);
  EXPECT_EQ(gb.width, ga.width);
  GraspDetectorConfig bad;
  bad.robust_offset_m = 0.02;  // beyond the finger
  EXPECT_FALSE(GraspDetector::Create(Boxes(), bad).ok());
}

TEST(GraspDetectorTest, ConfigAndMeshAreChecked) {
  GraspDetectorConfig c;
  c.approach_cone_deg = 120;
  auto det = GraspDetector::Create(Boxes(), c);
  ASSERT_FALSE(det.ok());
  EXPECT_NE(det.status().message().find("approach_cone_deg"), std::string::npos);
  c = {};
  c.max_collision_checks = 0;
  EXPECT_FALSE(GraspDetector::Create(Boxes(), c).ok());
  EXPECT_FALSE(GraspDetector::Create(std::make_shared<TriangleMesh>()).ok());
  EXPECT_FALSE(GraspDetector::Create(nullptr).ok());
}

}  // namespace
}  // namespace ngf::grasp
