#include "ngf/geometry/sdf_from_mesh.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "ngf/geometry/mesh_ops.h"

namespace ngf::geometry {
namespace {

using ::testing::HasSubstr;

double BoxDistance(const Vec3d& p, const Vec3d& lo, const Vec3d& hi) {
  const Vec3d c = (lo + hi) / 2, half = (hi - lo) / 2;
  const Vec3d q = (p - c).cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

TEST(SdfFromMeshTest, GridIsSdfGens) {
  const TriangleMesh box = MakeBox(Vec3f(-0.02f, 0.01f, 0.0f), Vec3f(0.07f, 0.04f, 0.03f));
  auto g = SdfGenGridFor(box);
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->dims, Vec3i(100, 100, 100));
  EXPECT_NEAR(g->dx, 0.09 / 90, 1e-9);  // the longest side over dim − 2·padding
  // Centred on the box centre: origin = centre − 50·dx.
  EXPECT_NEAR(g->origin.x(), 0.025 - 50 * 0.001, 1e-7);
  EXPECT_NEAR(g->origin.y(), 0.025 - 50 * 0.001, 1e-7);
  EXPECT_NEAR(g->origin.z(), 0.015 - 50 * 0.001, 1e-7);
  EXPECT_EQ(g->dx, RoundToSdfText(g->dx));
  EXPECT_FALSE(SdfGenGridFor(box, {.dim = 10, .padding = 5}).ok());
  EXPECT_FALSE(SdfGenGridFor(TriangleMesh()).ok());
}

TEST(SdfFromMeshTest, BoxValuesAreSignedDistances) {
  const Vec3d lo(-0.02, 0.01, 0.0), hi(0.07, 0.04, 0.03);
  const TriangleMesh box = MakeBox(lo.cast<float>(), hi.cast<float>());
  SdfOptions options;
  options.dim = 60;
  options.padding = 5;
  auto g = ComputeSdf(box, options);
  ASSERT_TRUE(g.ok()) << g.status();
  ASSERT_EQ(g->values.size(), 60u * 60 * 60);
  double max_band_error = 0, max_far_error = 0;
  int inside = 0;
  for (int k = 0; k < 60; ++k) {
    for (int j = 0; j < 60; ++j) {
      for (int i = 0; i < 60; ++i) {
        const double truth = BoxDistance(g->NodePosition(i, j, k), lo, hi);
        const double v = g->at(i, j, k);
        if (std::fabs(truth) > 1e-6) {
          ASSERT_EQ(v < 0, truth < 0) << i << " " << j << " " << k << ": " << v << " vs " << truth;
        }
        inside += v < 0;
        const double err = std::fabs(v - truth);
        (std::fabs(truth) < 3 * g->dx ? max_band_error : max_far_error) =
            std::max(std::fabs(truth) < 3 * g->dx ? max_band_error : max_far_error, err);
      }
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_LT(max_band_error, 1e-6);        // exact (float) distances, 6-digit rounding
  EXPECT_LT(max_far_error, 0.5 * g->dx);  // propagated closest points: upper bounds
  auto check = CheckSdfAgainstMesh(*g, box, options);
  ASSERT_TRUE(check.ok()) << check.status();
  EXPECT_TRUE(check->grid_matches) << check->grid_mismatch;
  EXPECT_GT(check->sign_checked, 100000u);
  EXPECT_EQ(check->sign_mismatches, 0u);
  EXPECT_LT(check->max_near_error, 1e-6);
  EXPECT_TRUE(check->Problems().empty());
}

TEST(SdfFromMeshTest, CheckFindsFlippedSignsAndAForeignGrid) {
  const TriangleMesh sphere = MakeSphere(Vec3f(0, 0, 0.03f), 0.03f, 24, 48);
  SdfOptions options;
  options.dim = 40;
  options.padding = 4;
  auto g = ComputeSdf(sphere, options);
  ASSERT_TRUE(g.ok()) << g.status();
  SdfGrid flipped = *g;
  for (double& v : flipped.values) v = -v;
  auto c1 = CheckSdfAgainstMesh(flipped, sphere, options);
  ASSERT_TRUE(c1.ok());
  auto c0 = CheckSdfAgainstMesh(*g, sphere, options);
  ASSERT_TRUE(c0.ok());
  EXPECT_LT(c0->sign_mismatches * 1000, c0->sign_checked);  // rows through the poles may differ
  EXPECT_GT(c1->sign_mismatches * 1000, 999 * c1->sign_checked);
  ASSERT_FALSE(c1->Problems().empty());
  EXPECT_THAT(c1->Problems()[0], HasSubstr("signs"));
  SdfGrid moved = *g;
  moved.origin.x() += 3 * moved.dx;
  auto c2 = CheckSdfAgainstMesh(moved, sphere, options);
  ASSERT_TRUE(c2.ok());
  EXPECT_FALSE(c2->grid_matches);
  EXPECT_THAT(c2->grid_mismatch, HasSubstr("origin"));
  EXPECT_GT(c2->max_near_error, 0.25 * moved.dx);
}

// A mesh with a hole still gets local signs: only nodes near the hole can be wrong.
TEST(SdfFromMeshTest, AHoleDoesNotFlipWholeRows) {
  TriangleMesh box = MakeBox(Vec3f(0, 0, 0), Vec3f(0.05f, 0.04f, 0.03f));
  box.faces.erase(box.faces.begin());  // one triangle of one face missing
  auto g = ComputeSdf(box, {.dim = 50, .padding = 5});
  ASSERT_TRUE(g.ok()) << g.status();
  auto check = CheckSdfAgainstMesh(*g, box, {.dim = 50, .padding = 5});
  ASSERT_TRUE(check.ok());
  EXPECT_LT(check->sign_mismatches * 20, check->sign_checked);
}

}  // namespace
}  // namespace ngf::geometry
