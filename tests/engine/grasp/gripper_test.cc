#include "ngf/grasp/gripper.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/grasp/approach_views.h"

namespace ngf::grasp {
namespace {

constexpr double kEps = 1e-6;

TEST(GripperTest, Constants) {
  EXPECT_EQ(kGripperHeightM, 0.02);
  EXPECT_EQ(kFingerWidthM, 0.01);
  EXPECT_EQ(kGripperDepthBaseM, 0.02);
  EXPECT_EQ(kPalmThicknessM, 0.01);
  EXPECT_EQ(kMaxGraspWidthM, 0.10);
  const GripperBox palm = PalmBox(0.06);
  EXPECT_NEAR(palm.min.x(), -0.03, 1e-15);
  EXPECT_NEAR(palm.max.x(), -0.02, 1e-15);
}

// w = 0.06, d = 0.03: left finger y ∈ (−0.04, −0.03), right (0.03, 0.04),
// fingers and inner x ∈ (−0.02, 0.03), palm x ∈ (−0.03, −0.02), all |z| < 0.01.
TEST(GripperTest, ClassifyHandPickedPoints) {
  const double w = 0.06, d = 0.03;
  auto cls = [&](double x, double y, double z) { return ClassifyGripperPoint({x, y, z}, w, d); };
  using R = GripperRegion;
  // Inner region: centre, and y exactly on ±w/2 (≤ on y, as graspnetAPI).
  EXPECT_EQ(cls(0, 0, 0), R::kInner);
  EXPECT_EQ(cls(0, -0.03, 0), R::kInner);
  EXPECT_EQ(cls(0, 0.03, 0), R::kInner);
  EXPECT_EQ(cls(0.03 - kEps, 0, 0), R::kInner);
  EXPECT_EQ(cls(0.03 + kEps, 0, 0), R::kNone);  // beyond the fingertips
  EXPECT_EQ(cls(0.03, 0, 0), R::kNone);         // strict on x
  EXPECT_EQ(cls(-0.02 + kEps, 0, 0), R::kInner);
  EXPECT_EQ(cls(0, 0, 0.01 - kEps), R::kInner);
  EXPECT_EQ(cls(0, 0, 0.01 + kEps), R::kNone);
  EXPECT_EQ(cls(0, 0, -0.01), R::kNone);  // strict on z
  // Left finger (−y side).
  EXPECT_EQ(cls(0, -0.03 - kEps, 0), R::kLeftFinger);
  EXPECT_EQ(cls(0, -0.04 + kEps, 0), R::kLeftFinger);
  EXPECT_EQ(cls(0, -0.04 - kEps, 0), R::kNone);
  EXPECT_EQ(cls(0, -0.04, 0), R::kNone);
  EXPECT_EQ(cls(0.03 - kEps, -0.035, 0), R::kLeftFinger);
  EXPECT_EQ(cls(0.03 + kEps, -0.035, 0), R::kNone);
  EXPECT_EQ(cls(-0.02 + kEps, -0.035, 0), R::kLeftFinger);
  EXPECT_EQ(cls(0, -0.035, 0.01 + kEps), R::kNone);
  // Right finger (+y side).
  EXPECT_EQ(cls(0, 0.03 + kEps, 0), R::kRightFinger);
  EXPECT_EQ(cls(0, 0.04 - kEps, 0), R::kRightFinger);
  EXPECT_EQ(cls(0, 0.04 + kEps, 0), R::kNone);
  EXPECT_EQ(cls(0.01, 0.035, -0.01 + kEps), R::kRightFinger);
  // Palm: −0.03 < x < −0.02, |y| < 0.04.
  EXPECT_EQ(cls(-0.025, 0, 0), R::kPalm);
  EXPECT_EQ(cls(-0.02 - kEps, 0, 0), R::kPalm);
  EXPECT_EQ(cls(-0.03 + kEps, 0, 0), R::kPalm);
  EXPECT_EQ(cls(-0.03 - kEps, 0, 0), R::kNone);
  EXPECT_EQ(cls(-0.02, 0, 0), R::kNone);  // the plane between palm and fingers
  EXPECT_EQ(cls(-0.025, 0.04 - kEps, 0), R::kPalm);
  EXPECT_EQ(cls(-0.025, -0.04 - kEps, 0), R::kNone);
  EXPECT_EQ(cls(-0.025, 0.035, 0), R::kPalm);  // below the right finger
  EXPECT_EQ(cls(-0.025, 0, 0.01 + kEps), R::kNone);
  // Behind the palm (no approach corridor in the evaluator).
  EXPECT_EQ(cls(-0.05, 0, 0), R::kNone);
  EXPECT_EQ(cls(std::nan(""), 0, 0), R::kNone);
}

TEST(GripperTest, BoxesAgreeWithClassification) {
  Rng rng(2);
  for (int k = 0; k < 20000; ++k) {
    const double w = rng.Uniform(0.0, 0.1), d = rng.Uniform(0.0, 0.04);
    const Vec3d q(rng.Uniform(-0.04, 0.05), rng.Uniform(-0.07, 0.07), rng.Uniform(-0.012, 0.012));
    const GripperRegion r = ClassifyGripperPoint(q, w, d);
    EXPECT_EQ(LeftFingerBox(w, d).Contains(q), r == GripperRegion::kLeftFinger);
    EXPECT_EQ(RightFingerBox(w, d).Contains(q), r == GripperRegion::kRightFinger);
    EXPECT_EQ(PalmBox(w).Contains(q), r == GripperRegion::kPalm);
    EXPECT_EQ(InnerBox(w, d).Contains(q), r == GripperRegion::kInner);
    if (r != GripperRegion::kNone) {
      EXPECT_TRUE(GripperBoundsInGripperFrame(w, d).Contains(q));
    }
  }
}

// Points on the surface of an axis-aligned cube of side `side` centred at `c`,
// on a regular grid of `n`×`n` per face.
std::vector<Vec3f> CubeSurface(const Vec3d& c, double side, int n) {
  std::vector<Vec3f> pts;
  const double h = side / 2;
  for (int axis = 0; axis < 3; ++axis) {
    for (int s = -1; s <= 1; s += 2) {
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          Vec3d p;
          p[axis] = s * h;
          p[(axis + 1) % 3] = -h + side * (i + 0.5) / n;
          p[(axis + 2) % 3] = -h + side * (j + 0.5) / n;
          pts.push_back((c + p).cast<float>());
        }
      }
    }
  }
  return pts;
}

// Top-down grasp of a 5 cm cube (centre at the origin, top face z = 0.025)
// across its ±y faces: approach −z, closing +y, grasp point 1.5 cm below the
// top face, depth 0.02 (fingertips at z = −0.01, palm at 0.03 < z < 0.04).
Grasp CubeGrasp(double width) {
  Grasp g;
  g.R = ViewpointToMatrix(Vec3d(0, 0, -1), 0.0);  // x = −z, y = +y, z = +x
  g.t = Vec3d(0, 0, 0.01);
  g.width = width;
  g.depth = 0.02;
  g.score = 1;
  return g;
}

TEST(GripperCheckTest, CubeGraspedAcrossFaces) {
  const std::vector<Vec3f> cube = CubeSurface(Vec3d::Zero(), 0.05, 20);  // 2.5 mm grid
  const GripperCheckResult open = CheckGripperPoints(CubeGrasp(0.07), cube);
  EXPECT_FALSE(open.collides);
  EXPECT_FALSE(open.collides_or_empty());
  EXPECT_EQ(open.num_finger_points, 0);
  EXPECT_EQ(open.num_palm_points, 0);
  // Inner region |x_W| < 0.01, |y_W| ≤ 0.035, −0.01 < z_W < 0.03 on the 2.5 mm
  // grid (coordinates ±0.00125 + k·0.0025): the ±y faces contribute 8 (x) × 14
  // (z) points each, the top face 8 (x) × 20 (y): 2·112 + 160 = 384.
  EXPECT_EQ(open.num_inner_points, 384);

  const GripperCheckResult narrow = CheckGripperPoints(CubeGrasp(0.04), cube);
  EXPECT_TRUE(narrow.collides);
  // Fingers at 0.02 < |y_W| < 0.03: both side faces (2·112) and the top-face
  // rows y = ±0.02125, ±0.02375 (8 × 4).
  EXPECT_EQ(narrow.num_finger_points, 224 + 32);
  EXPECT_EQ(narrow.num_palm_points, 0);

  // Pushed down by 1 cm the palm (0.02 < z_W < 0.03) touches the top face.
  Grasp deep = CubeGrasp(0.07);
  deep.t.z() = 0.0;
  const GripperCheckResult palm = CheckGripperPoints(deep, cube);
  EXPECT_TRUE(palm.collides);
  // Palm |y_W| < 0.045: the whole top-face strip (8 × 20) and the side-face rows
  // z = 0.02125, 0.02375 (2 faces × 8 × 2).
  EXPECT_EQ(palm.num_palm_points, 8 * 20 + 32);
  EXPECT_EQ(palm.num_finger_points, 0);

  // Grasping empty space next to the cube: no collision, but empty.
  Grasp away = CubeGrasp(0.07);
  away.t = Vec3d(0.2, 0, 0.01);
  const GripperCheckResult empty = CheckGripperPoints(away, cube);
  EXPECT_FALSE(empty.collides);
  EXPECT_EQ(empty.num_inner_points, 0);
  EXPECT_TRUE(empty.collides_or_empty());
}

TEST(GripperCheckTest, InvariantUnderRigidMotionAndPrefilter) {
  const std::vector<Vec3f> cube_local = CubeSurface(Vec3d::Zero(), 0.05, 20);
  Rng rng(8);
  for (int trial = 0; trial < 10; ++trial) {
    const SE3 T(Quatd(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal()),
                Vec3d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5), rng.Uniform(0, 0.3)));
    std::vector<Vec3d> cube;
    for (const Vec3f& p : cube_local) cube.push_back(T * p.cast<double>());
    for (double w : {0.04, 0.07}) {
      const Grasp g = CubeGrasp(w).Transformed(T);
      GripperCheckOptions no_filter;
      no_filter.bbox_prefilter = false;
      const GripperCheckResult a = CheckGripperPoints(g, cube);
      const GripperCheckResult b = CheckGripperPoints(g, cube, no_filter);
      EXPECT_EQ(a.collides, w < 0.05);
      EXPECT_EQ(a.collides, b.collides);
      EXPECT_EQ(a.num_inner_points, b.num_inner_points);
      EXPECT_EQ(a.num_finger_points, b.num_finger_points);
      // Same counts as in the cube frame (no point is near a box boundary).
      const GripperCheckResult local = CheckGripperPoints(CubeGrasp(w), cube_local);
      EXPECT_EQ(a.num_inner_points, local.num_inner_points);
      EXPECT_EQ(a.num_finger_points, local.num_finger_points);
    }
  }
  // Random clouds around random grasps: prefilter never changes the result.
  for (int trial = 0; trial < 50; ++trial) {
    Grasp g;
    g.R = ViewpointToMatrix(Vec3d(rng.Normal(), rng.Normal(), rng.Normal()), rng.Uniform(0, 3));
    g.t = Vec3d(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1));
    g.width = rng.Uniform(0, 0.1);
    g.depth = 0.01 * (1 + rng.UniformInt(4));
    std::vector<Vec3f> cloud;
    for (int k = 0; k < 3000; ++k) {
      cloud.push_back((g.t + Vec3d(rng.Normal(0, 0.03), rng.Normal(0, 0.03), rng.Normal(0, 0.03)))
                          .cast<float>());
    }
    GripperCheckOptions no_filter;
    no_filter.bbox_prefilter = false;
    const GripperCheckResult a = CheckGripperPoints(g, cloud);
    const GripperCheckResult b = CheckGripperPoints(g, cloud, no_filter);
    EXPECT_EQ(a.collides, b.collides);
    EXPECT_EQ(a.num_inner_points, b.num_inner_points);
    EXPECT_EQ(a.num_finger_points, b.num_finger_points);
    EXPECT_EQ(a.num_palm_points, b.num_palm_points);
  }
}

TEST(GripperCheckTest, StopAtFirstCollision) {
  const std::vector<Vec3f> cube = CubeSurface(Vec3d::Zero(), 0.05, 20);
  GripperCheckOptions stop;
  stop.stop_at_first_collision = true;
  const GripperCheckResult r = CheckGripperPoints(CubeGrasp(0.04), cube, stop);
  EXPECT_TRUE(r.collides);
  EXPECT_EQ(r.num_finger_points + r.num_palm_points, 1);
}

TEST(GripperMeshTest, BoxesMatchCollisionGeometry) {
  const double w = 0.05, d = 0.03;
  const TriangleMesh local = GripperMeshInGripperFrame(w, d);
  EXPECT_EQ(local.num_vertices(), 24u);
  EXPECT_EQ(local.num_faces(), 36u);
  EXPECT_TRUE(local.Validate().ok());
  // Vertices are the box corners.
  const GripperBox left = LeftFingerBox(w, d);
  for (int k = 0; k < 8; ++k) {
    const Vec3f v = local.vertices[k];
    EXPECT_NEAR(v.x(), (k & 1) ? left.max.x() : left.min.x(), 1e-7);
    EXPECT_NEAR(v.y(), (k & 2) ? left.max.y() : left.min.y(), 1e-7);
    EXPECT_NEAR(v.z(), (k & 4) ? left.max.z() : left.min.z(), 1e-7);
  }
  // Faces point outward: the normal of each face points away from its box centre,
  // and a closed box has zero summed area vector.
  for (size_t b = 0; b < 3; ++b) {
    Vec3f centre = Vec3f::Zero();
    for (int k = 0; k < 8; ++k) centre += local.vertices[8 * b + k] / 8.0f;
    Vec3f sum = Vec3f::Zero();
    for (size_t f = 12 * b; f < 12 * b + 12; ++f) {
      const auto& tri = local.faces[f];
      const Vec3f a = local.vertices[tri[0]], bb = local.vertices[tri[1]],
                  c = local.vertices[tri[2]];
      const Vec3f n = (bb - a).cross(c - a);
      EXPECT_GT(n.dot((a + bb + c) / 3.0f - centre), 0.0f) << "box " << b << " face " << f;
      sum += n;
    }
    EXPECT_LT(sum.norm(), 1e-8f);
  }

  GripperMeshOptions opts;
  opts.include_inner = true;
  opts.color = Rgb8{255, 0, 0};
  const Grasp g = CubeGrasp(0.07);
  const TriangleMesh placed = GripperMesh(g, opts);
  EXPECT_EQ(placed.num_vertices(), 32u);
  EXPECT_EQ(placed.colors.size(), 32u);
  EXPECT_TRUE(placed.Validate().ok());
  // Palm vertices lie above the cube top (z_W between 0.03 and 0.04).
  for (int k = 16; k < 24; ++k) {
    EXPECT_GT(placed.vertices[k].z(), 0.03f - 1e-6f);
    EXPECT_LT(placed.vertices[k].z(), 0.04f + 1e-6f);
  }
  GraspGroup group({g, CubeGrasp(0.04), CubeGrasp(0.05)});
  EXPECT_EQ(GripperMeshes(group, 2).num_faces(), 72u);
}

}  // namespace
}  // namespace ngf::grasp
