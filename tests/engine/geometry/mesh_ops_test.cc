#include "ngf/geometry/mesh_ops.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace ngf::geometry {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(MeshOpsTest, BoxAreaVolumeCentroidAndNormals) {
  const TriangleMesh box = MakeBox(Vec3f(-1, 0, 2), Vec3f(1, 3, 6));  // 2 × 3 × 4
  ASSERT_TRUE(box.Validate().ok());
  EXPECT_EQ(box.num_faces(), 12u);
  EXPECT_NEAR(SurfaceArea(box), 2 * (2 * 3 + 3 * 4 + 2 * 4), 1e-5);
  Vec3d centroid;
  EXPECT_NEAR(EnclosedVolume(box, &centroid), 24.0, 1e-5);
  EXPECT_LT((centroid - Vec3d(0, 1.5, 4)).norm(), 1e-6);
  // Every face normal is an outward axis.
  const Vec3f c(0, 1.5f, 4);
  for (size_t f = 0; f < box.num_faces(); ++f) {
    const Vec3f n = FaceNormal(box, f);
    EXPECT_NEAR(n.norm(), 1.0f, 1e-6);
    EXPECT_NEAR(n.cwiseAbs().maxCoeff(), 1.0f, 1e-6);
    const Vec3f mid = (box.vertices[box.faces[f][0]] + box.vertices[box.faces[f][1]] +
                       box.vertices[box.faces[f][2]]) /
                      3.0f;
    EXPECT_GT(n.dot(mid - c), 0.0f) << "face " << f;
  }
}

// The degenerate object meshes of issue 11 (GraspNet models and library objects alike).
TEST(MeshOpsTest, CheckObjectMeshRefusesDegenerateMeshes) {
  const TriangleMesh box = MakeBox(Vec3f(-0.02f, -0.03f, 0.0f), Vec3f(0.02f, 0.03f, 0.05f));
  EXPECT_TRUE(CheckObjectMesh(box).ok());
  auto expect_refused = [](const TriangleMesh& m, const std::string& what) {
    const absl::Status st = CheckObjectMesh(m);
    ASSERT_FALSE(st.ok()) << what;
    EXPECT_NE(st.message().find(what), std::string::npos) << st;
  };
  TriangleMesh coincident = box;
  for (Vec3f& v : coincident.vertices) v = Vec3f(0.1f, 0.2f, 0.3f);
  expect_refused(coincident, "12 of 12 faces have no area");
  TriangleMesh zero_faces = box;
  for (Triangle& f : zero_faces.faces) f = Triangle{0, 0, 0};
  expect_refused(zero_faces, "12 of 12 faces have no area");
  TriangleMesh speck = box;
  for (Vec3f& v : speck.vertices) v *= 1e-4f;
  expect_refused(speck, "is outside [0.001, 2] m");
  TriangleMesh room = box;
  for (Vec3f& v : room.vertices) v *= 100.0f;
  expect_refused(room, "is outside [0.001, 2] m");
  expect_refused(TriangleMesh(), "no faces");
}

TEST(MeshOpsTest, SphereAreaAndVolumeConvergeToAnalytic) {
  const float r = 0.7f;
  const TriangleMesh s = MakeSphere(Vec3f(0.1f, -0.2f, 0.3f), r, 128, 256);
  ASSERT_TRUE(s.Validate().ok());
  EXPECT_EQ(s.num_faces(), 2u * 256 * 127);
  EXPECT_EQ(s.num_vertices(), 2u + 127 * 256);
  const double area = 4 * kPi * r * r;
  const double volume = 4.0 / 3.0 * kPi * r * r * r;
  // A polyhedron inscribed in the sphere is slightly smaller.
  EXPECT_NEAR(SurfaceArea(s), area, 1e-3 * area);
  EXPECT_LT(SurfaceArea(s), area);
  Vec3d centroid;
  const double v = EnclosedVolume(s, &centroid);
  EXPECT_NEAR(v, volume, 1e-3 * volume);
  EXPECT_LT(v, volume);
  EXPECT_LT((centroid - Vec3d(0.1, -0.2, 0.3)).norm(), 1e-5);
  // Outward: positive volume, and vertex normals point away from the centre.
  TriangleMesh withn = s;
  ComputeVertexNormals(&withn);
  ASSERT_EQ(withn.normals.size(), withn.num_vertices());
  for (size_t i = 0; i < withn.num_vertices(); i += 97) {
    const Vec3f radial = (withn.vertices[i] - Vec3f(0.1f, -0.2f, 0.3f)).normalized();
    EXPECT_GT(withn.normals[i].dot(radial), 0.999f) << "vertex " << i;
  }
}

TEST(MeshOpsTest, CoarseSphereIsClosed) {
  // Every directed edge appears exactly once and its reverse exactly once.
  const TriangleMesh s = MakeSphere(Vec3f::Zero(), 1.0f, 5, 7);
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const Triangle& f : s.faces) {
    for (int k = 0; k < 3; ++k) ++edges[{f[k], f[(k + 1) % 3]}];
  }
  for (const auto& [e, count] : edges) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(edges.count({e.second, e.first}), 1u);
  }
  EXPECT_GT(EnclosedVolume(s), 0.0);
}

TEST(MeshOpsTest, TransformedMovesVerticesAndRotatesNormals) {
  TriangleMesh box = MakeBox(Vec3f(0, 0, 0), Vec3f(1, 2, 3));
  ComputeVertexNormals(&box);
  const SE3 T(Quatd(Eigen::AngleAxisd(0.9, Vec3d(1, -2, 0.5).normalized())), Vec3d(3, -1, 2));
  const TriangleMesh moved = Transformed(box, T);
  ASSERT_EQ(moved.num_vertices(), box.num_vertices());
  ASSERT_EQ(moved.faces, box.faces);
  for (size_t i = 0; i < box.num_vertices(); ++i) {
    EXPECT_LT((moved.vertices[i].cast<double>() - T * box.vertices[i].cast<double>()).norm(), 1e-5);
    EXPECT_LT((moved.normals[i].cast<double>() - T.Rotate(box.normals[i].cast<double>())).norm(),
              1e-5);
  }
  for (size_t f = 0; f < box.num_faces(); ++f) {
    EXPECT_LT(
        (FaceNormal(moved, f).cast<double>() - T.Rotate(FaceNormal(box, f).cast<double>())).norm(),
        1e-5);
  }
  EXPECT_NEAR(EnclosedVolume(moved), 6.0, 1e-4);
  EXPECT_NEAR(SurfaceArea(moved), SurfaceArea(box), 1e-4);
}

TEST(MeshOpsTest, FaceNormalOfDegenerateFaceIsZero) {
  TriangleMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(2, 0, 0)};
  m.faces = {{0, 1, 2}};
  EXPECT_EQ(FaceNormal(m, 0), Vec3f::Zero());
  EXPECT_EQ(SurfaceArea(m), 0.0);
  Rng rng(1);
  EXPECT_TRUE(SampleSurface(m, 10, &rng).empty());
}

TEST(MeshOpsTest, MergeOffsetsIndicesAndKeepsCommonAttributes) {
  TriangleMesh a = MakeBox(Vec3f(0, 0, 0), Vec3f(1, 1, 1));
  TriangleMesh b = MakeSphere(Vec3f(3, 0, 0), 0.5f, 6, 8);
  a.colors.assign(a.num_vertices(), Rgb8{255, 0, 0});
  b.colors.assign(b.num_vertices(), Rgb8{0, 255, 0});
  a.vertex_scalars.emplace_back("graspness", std::vector<float>(a.num_vertices(), 0.25f));
  a.vertex_scalars.emplace_back("only_a", std::vector<float>(a.num_vertices(), 1.0f));
  b.vertex_scalars.emplace_back("graspness", std::vector<float>(b.num_vertices(), 0.75f));
  ComputeVertexNormals(&b);  // only b has normals → dropped

  const TriangleMesh m = Merge({&a, &b});
  ASSERT_TRUE(m.Validate().ok()) << m.Validate();
  EXPECT_EQ(m.num_vertices(), a.num_vertices() + b.num_vertices());
  EXPECT_EQ(m.num_faces(), a.num_faces() + b.num_faces());
  EXPECT_FALSE(m.has_normals());
  ASSERT_TRUE(m.has_colors());
  EXPECT_EQ(m.colors.front(), (Rgb8{255, 0, 0}));
  EXPECT_EQ(m.colors.back(), (Rgb8{0, 255, 0}));
  ASSERT_EQ(m.vertex_scalars.size(), 1u);
  const std::vector<float>* g = m.FindScalar("graspness");
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->front(), 0.25f);
  EXPECT_EQ(g->back(), 0.75f);
  const uint32_t off = static_cast<uint32_t>(a.num_vertices());
  for (size_t f = 0; f < b.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(m.faces[a.num_faces() + f][k], b.faces[f][k] + off);
  }
  EXPECT_NEAR(SurfaceArea(m), SurfaceArea(a) + SurfaceArea(b), 1e-6);
  EXPECT_NEAR(EnclosedVolume(m), EnclosedVolume(a) + EnclosedVolume(b), 1e-6);
  EXPECT_EQ(Merge({}).num_vertices(), 0u);
}

TEST(MeshOpsTest, SamplesLieOnTheSurfaceAndFaceCountsFollowArea) {
  // A box with very different face areas: 1 × 2 × 5.
  const TriangleMesh box = MakeBox(Vec3f(0, 0, 0), Vec3f(1, 2, 5));
  Rng rng(42);
  const size_t n = 200000;
  const std::vector<SurfaceSample> samples = SampleSurface(box, n, &rng);
  ASSERT_EQ(samples.size(), n);
  std::vector<double> counts(box.num_faces(), 0.0);
  for (const SurfaceSample& s : samples) {
    ASSERT_LT(s.face, box.num_faces());
    counts[s.face] += 1;
    EXPECT_EQ(s.normal, FaceNormal(box, s.face));
    // On the face's plane and inside the box.
    const Vec3f v0 = box.vertices[box.faces[s.face][0]];
    EXPECT_NEAR((s.point - v0).dot(s.normal), 0.0f, 1e-5f);
    EXPECT_TRUE(box.Bounds().Padded(1e-5f).Contains(s.point));
  }
  const double total = SurfaceArea(box);
  double chi2 = 0.0;
  for (size_t f = 0; f < box.num_faces(); ++f) {
    const double expected = n *
                            (0.5 *
                             [&] {
                               const Vec3d a = box.vertices[box.faces[f][0]].cast<double>();
                               return (box.vertices[box.faces[f][1]].cast<double>() - a)
                                   .cross(box.vertices[box.faces[f][2]].cast<double>() - a)
                                   .norm();
                             }()) /
                            total;
    chi2 += (counts[f] - expected) * (counts[f] - expected) / expected;
  }
  // 11 degrees of freedom: P(chi2 > 40) < 1e-4.
  EXPECT_LT(chi2, 40.0);
}

TEST(MeshOpsTest, SamplesAreUniformWithinATriangle) {
  // Split a triangle into 4 congruent sub-triangles (midpoints); each gets 1/4.
  TriangleMesh t;
  t.vertices = {Vec3f(0, 0, 0), Vec3f(2, 0, 0), Vec3f(0, 1, 0)};
  t.faces = {{0, 1, 2}};
  Rng rng(7);
  const size_t n = 100000;
  int counts[4] = {0, 0, 0, 0};
  for (const SurfaceSample& s : SampleSurface(t, n, &rng)) {
    const double x = s.point.x() / 2.0, y = s.point.y();  // map to the unit right triangle
    ASSERT_GE(x, -1e-6);
    ASSERT_GE(y, -1e-6);
    ASSERT_LE(x + y, 1 + 1e-6);
    if (x > 0.5) {
      ++counts[0];
    } else if (y > 0.5) {
      ++counts[1];
    } else if (x + y < 0.5) {
      ++counts[2];
    } else {
      ++counts[3];
    }
  }
  double chi2 = 0;
  for (int c : counts) chi2 += (c - n / 4.0) * (c - n / 4.0) / (n / 4.0);
  EXPECT_LT(chi2, 25.0);  // 3 degrees of freedom
}

TEST(MeshOpsTest, SamplingIsDeterministicForASeed) {
  const TriangleMesh s = MakeSphere(Vec3f::Zero(), 1.0f, 8, 16);
  Rng a(5), b(5);
  const auto sa = SampleSurface(s, 100, &a);
  const auto sb = SampleSurface(s, 100, &b);
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa[i].point, sb[i].point);
    EXPECT_EQ(sa[i].face, sb[i].face);
  }
}

}  // namespace
}  // namespace ngf::geometry
