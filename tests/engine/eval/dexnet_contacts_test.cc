#include "ngf/eval/dexnet_contacts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "ngf/core/random.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/grasp/antipodal.h"
#include "ngf/reference/dexnet_contacts.h"

namespace ngf::eval {
namespace {

// A dim³ grid with spacing dx centred on `center`, values f(node) rounded to the file's 6 digits
// (unless `exact`).
SdfGrid AnalyticGrid(const Vec3d& center, double dx, int dim,
                     const std::function<double(const Vec3d&)>& f, bool exact = false) {
  SdfGrid g;
  g.dims = Vec3i::Constant(dim);
  g.dx = dx;
  g.origin = center - Vec3d::Constant(dim / 2 * dx);
  g.values.resize(g.num_nodes());
  for (int k = 0; k < dim; ++k) {
    for (int j = 0; j < dim; ++j) {
      for (int i = 0; i < dim; ++i) {
        const double v = f(g.NodePosition(i, j, k));
        g.values[g.Index(i, j, k)] = exact ? v : RoundToSdfText(v);
      }
    }
  }
  return g;
}

double BoxDistance(const Vec3d& p, const Vec3d& half) {
  const Vec3d q = p.cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

Vec3d RandomUnit(Rng* rng) {
  return Vec3d(rng->Normal(), rng->Normal(), rng->Normal()).normalized();
}

// The product and the reference agree exactly on every grasp.
void ExpectSameAsReference(const DexNetSdf& sdf, const Vec3d& center, const Vec3d& axis,
                           double width) {
  const SdfJawContacts a = sdf.CloseFingers(center, axis, width);
  const reference::DexNetContactsReference b =
      reference::DexNetCloseFingersReference(sdf.grid(), center, axis, width);
  SCOPED_TRACE(::testing::Message() << "center " << center.transpose() << " axis "
                                    << axis.transpose() << " width " << width);
  ASSERT_EQ(a.found, b.found);
  for (int jaw = 0; jaw < 2; ++jaw) {
    ASSERT_EQ(a.jaw_found[jaw], b.jaw_found[jaw]) << "jaw " << jaw;
    if (!a.jaw_found[jaw]) continue;
    EXPECT_LT((a.point[jaw] - b.point[jaw]).norm(), 1e-12) << "jaw " << jaw;
    // SVD and the symmetric eigensolver agree on the plane normal to rounding.
    EXPECT_LT((a.normal[jaw] - b.normal[jaw]).norm(), 1e-6) << "jaw " << jaw;
  }
  const double score_a =
      grasp::ScanFriction(DexNetRequiredFriction(a), grasp::kEvalFrictionCoefficients);
  EXPECT_EQ(score_a, reference::DexNetGraspScoreReference(b));
}

TEST(DexNetSdfTest, ValueIsTrilinearAndOutOfGridIsFar) {
  const SdfGrid grid = AnalyticGrid(
      Vec3d::Zero(), 0.001, 20,
      [](const Vec3d& p) {
        return p.x() + 2 * p.y() - 3 * p.z();  // linear: trilinear interpolation is exact
      },
      true);
  auto sdf = DexNetSdf::Create(grid);
  ASSERT_TRUE(sdf.ok()) << sdf.status();
  Rng rng(3);
  for (int n = 0; n < 200; ++n) {
    const Vec3d g(rng.Uniform(0, 19), rng.Uniform(0, 19), rng.Uniform(0, 19));
    const Vec3d p = (*sdf)->ToObject(g);
    EXPECT_NEAR((*sdf)->Value(g), p.x() + 2 * p.y() - 3 * p.z(), 1e-8);  // float32 casts
    EXPECT_NEAR((*sdf)->Value(g), reference::DexNetValueReference(grid, g), 1e-15);
  }
  // [n−1, n) reads the last face; below 0 or at n is out of the grid: positive and far.
  EXPECT_NEAR((*sdf)->Value(Vec3d(19.5, 3, 3)), (*sdf)->Value(Vec3d(19, 3, 3)), 1e-15);
  EXPECT_GT((*sdf)->Value(Vec3d(-1, 3, 3)), (*sdf)->surface_threshold());
  EXPECT_GT((*sdf)->Value(Vec3d(3, 20, 3)), (*sdf)->surface_threshold());
}

TEST(DexNetSdfTest, ZeroCrossingOfAParabolaAndItsRejections) {
  const Vec3d x1(0, 0, 0), x2(0.5, 0, 0), x3(1, 0, 0);
  auto f = [](double t) { return (t - 0.3) * (t + 2.0); };  // roots 0.3 and −2
  const auto zc = FindZeroCrossingQuadratic(x1, f(0), x2, f(0.5), x3, f(1));
  ASSERT_TRUE(zc.has_value());
  EXPECT_NEAR(zc->x(), 0.3, 1e-12);
  // Exactly linear samples: |w0| < 1e-10 rejects even the valid linear root.
  EXPECT_FALSE(FindZeroCrossingQuadratic(x1, 0.1, x2, 0.0, x3, -0.1).has_value());
  // A root beyond one cell is rejected.
  auto far = [](double t) { return (t - 1.5) * (t + 2.0); };
  EXPECT_FALSE(FindZeroCrossingQuadratic(x1, far(0), x2, far(0.5), x3, far(1)).has_value());
  // No real root: the vertex.
  auto above = [](double t) { return (t - 0.4) * (t - 0.4) + 0.01; };
  const auto v = FindZeroCrossingQuadratic(x1, above(0), x2, above(0.5), x3, above(1));
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(v->x(), 0.4, 1e-12);
  for (auto fn : {+[](double t) { return (t - 0.3) * (t + 2.0); },
                  +[](double t) { return (t - 0.4) * (t - 0.4) + 0.01; },
                  +[](double t) { return 0.1 - 0.2 * t; }}) {
    const auto a = FindZeroCrossingQuadratic(x1, fn(0), x2, fn(0.5), x3, fn(1));
    const auto b = reference::DexNetZeroCrossingReference(x1, fn(0), x2, fn(0.5), x3, fn(1));
    ASSERT_EQ(a.has_value(), b.has_value());
    if (a) {
      EXPECT_LT((*a - *b).norm(), 1e-12);
    }
  }
}

TEST(DexNetSdfTest, SphereEqualsReferenceAndLiesOnTheSurface) {
  const double r = 0.03, dx = 0.07 / 90;
  auto sdf =
      DexNetSdf::Create(AnalyticGrid(Vec3d(0.01, -0.02, 0.005), dx, 100, [&](const Vec3d& p) {
        return (p - Vec3d(0.01, -0.02, 0.005)).norm() - r;
      }));
  ASSERT_TRUE(sdf.ok()) << sdf.status();
  Rng rng(11);
  int found = 0;
  for (int n = 0; n < 60; ++n) {
    const Vec3d c = Vec3d(0.01, -0.02, 0.005) + 0.3 * r * RandomUnit(&rng);
    const Vec3d axis = RandomUnit(&rng);
    const double width = rng.Uniform(2.2 * r, 3.0 * r);
    ExpectSameAsReference(**sdf, c, axis, width);
    const SdfJawContacts contacts = (*sdf)->CloseFingers(c, axis, width);
    if (!contacts.found) continue;
    ++found;
    for (int jaw = 0; jaw < 2; ++jaw) {
      EXPECT_NEAR((contacts.point[jaw] - Vec3d(0.01, -0.02, 0.005)).norm(), r, 0.25 * dx);
    }
  }
  EXPECT_GT(found, 50);
  // A grasp through the centre needs little friction (the plane-fit normal is a few degrees off).
  const SdfJawContacts centred =
      (*sdf)->CloseFingers(Vec3d(0.01, -0.02, 0.005), Vec3d(0, 0.6, 0.8), 0.08);
  ASSERT_TRUE(centred.found);
  EXPECT_LT(DexNetRequiredFriction(centred), 0.1);
}

TEST(DexNetSdfTest, BoxEdgeEqualsReference) {
  const Vec3d half(0.02, 0.015, 0.01);
  const double dx = 0.04 / 90;
  auto sdf = DexNetSdf::Create(
      AnalyticGrid(Vec3d::Zero(), dx, 100, [&](const Vec3d& p) { return BoxDistance(p, half); }));
  ASSERT_TRUE(sdf.ok()) << sdf.status();
  Rng rng(5);
  for (int n = 0; n < 60; ++n) {
    // Closing lines that pass within ~2 cells of the edge x = +0.02, y = +0.015 at varied angles.
    const Vec3d c(half.x() - rng.Uniform(0, 2.5) * dx, half.y() - rng.Uniform(0, 2.5) * dx,
                  rng.Uniform(-0.008, 0.008));
    const double a = rng.Uniform(-0.6, 0.6);
    const Vec3d axis = Vec3d(std::cos(a), 0, std::sin(a)).normalized();
    ExpectSameAsReference(**sdf, c - Vec3d(half.x(), 0, 0), axis, rng.Uniform(0.045, 0.06));
    ExpectSameAsReference(**sdf, c, RandomUnit(&rng), rng.Uniform(0.01, 0.03));
  }
}

// On a flat, axis-aligned face the SDF is exactly linear along a perpendicular closing line, so
// every zero-crossing fit is near-linear and rejected: dex-net's jaw marches on past the surface.
// The exact mesh model finds the face.
TEST(DexNetSdfTest, FlatFaceDegenerateFitEqualsReferenceAndMissesTheFace) {
  const Vec3d half(0.02, 0.015, 0.01);
  const double dx = 0.04 / 90;
  auto sdf = DexNetSdf::Create(AnalyticGrid(
      Vec3d::Zero(), dx, 100, [&](const Vec3d& p) { return BoxDistance(p, half); }, true));
  ASSERT_TRUE(sdf.ok()) << sdf.status();
  const Vec3d center(0.0, 0.003, -0.002), axis(1, 0, 0);
  const double width = 0.06;
  ExpectSameAsReference(**sdf, center, axis, width);
  const SdfJawContacts graspnet = (*sdf)->CloseFingers(center, axis, width);

  auto mesh = std::make_shared<const TriangleMesh>(
      geometry::MakeBox(-half.cast<float>(), half.cast<float>()));
  auto surface = grasp::ContactSurface::Create(mesh);
  ASSERT_TRUE(surface.ok()) << surface.status();
  const grasp::JawContacts exact =
      (*surface)->CloseJaws(center.cast<float>(), axis.cast<float>(), static_cast<float>(width));
  ASSERT_TRUE(exact.found);
  EXPECT_NEAR(exact.point[0].x(), -half.x(), 1e-6);
  EXPECT_NEAR(exact.point[1].x(), half.x(), 1e-6);
  EXPECT_LT(grasp::RequiredFriction(exact), 1e-6);
  // dex-net: no contact on either jaw, so the perfect grasp scores −1.
  EXPECT_FALSE(graspnet.jaw_found[0]);
  EXPECT_FALSE(graspnet.jaw_found[1]);
  EXPECT_EQ(grasp::ScanFriction(DexNetRequiredFriction(graspnet), grasp::kEvalFrictionCoefficients),
            -1);
  // Off the axis grid lines the same face is found (the fit is curved by the interpolation).
  ExpectSameAsReference(**sdf, center, Vec3d(1, 0.3, 0.2).normalized(), width);
}

// A hollow part (a 1.5 mm wall around a cavity, like a Lego brick), its SDF rounded to the file's
// 6 digits: the fits on the flat outer face are near-linear and rejected, the march goes on
// through the wall, and the contact is taken on the cavity's side, inside the part. The exact
// mesh model touches the outer face.
TEST(DexNetSdfTest, HollowWallEqualsReferenceAndTakesTheInnerWall) {
  const Vec3d outer(0.016, 0.016, 0.01), inner(0.0145, 0.0145, 0.0085);
  const double dx = 0.032 / 90;
  auto sdf = DexNetSdf::Create(AnalyticGrid(Vec3d::Zero(), dx, 100, [&](const Vec3d& p) {
    return std::max(BoxDistance(p, outer), -BoxDistance(p, inner));
  }));
  ASSERT_TRUE(sdf.ok()) << sdf.status();
  TriangleMesh mesh = geometry::MakeBox(-outer.cast<float>(), outer.cast<float>());
  TriangleMesh cavity = geometry::MakeBox(-inner.cast<float>(), inner.cast<float>());
  for (Triangle& t : cavity.faces) std::swap(t[1], t[2]);  // facing into the cavity
  mesh = geometry::Merge({&mesh, &cavity});
  auto surface = grasp::ContactSurface::Create(std::make_shared<const TriangleMesh>(mesh));
  ASSERT_TRUE(surface.ok()) << surface.status();

  Rng rng(8);
  int inner_wall = 0, outer_face = 0;
  for (int n = 0; n < 60; ++n) {
    const Vec3d c(rng.Uniform(-0.002, 0.002), rng.Uniform(-0.01, 0.01), rng.Uniform(-0.006, 0.006));
    const double width = rng.Uniform(0.035, 0.05);
    ExpectSameAsReference(**sdf, c, Vec3d(1, 0, 0), width);
    ExpectSameAsReference(**sdf, c, RandomUnit(&rng), width);
    const SdfJawContacts k = (*sdf)->CloseFingers(c, Vec3d(1, 0, 0), width);
    const grasp::JawContacts exact = (*surface)->CloseJaws(c.cast<float>(), Vec3f(1, 0, 0), width);
    ASSERT_TRUE(exact.found);
    for (int jaw = 0; jaw < 2; ++jaw) {
      EXPECT_NEAR(std::fabs(exact.point[jaw].x()), outer.x(), 1e-6);
      if (!k.jaw_found[jaw]) continue;
      const double x = std::fabs(k.point[jaw].x());
      inner_wall += std::fabs(x - inner.x()) < 0.5 * dx;
      outer_face += std::fabs(x - outer.x()) < 0.5 * dx;
    }
  }
  EXPECT_GT(inner_wall, 80);  // of 120 jaws
  EXPECT_LT(outer_face, 10);
}

TEST(DexNetSdfTest, CreateRejectsAnInvalidGrid) {
  SdfGrid g;
  g.dims = Vec3i(2, 2, 2);
  g.dx = 0.001;
  g.values.assign(7, 0.0);
  EXPECT_FALSE(DexNetSdf::Create(g).ok());
  g.values.assign(8, 0.0);
  g.dx = -1;
  EXPECT_FALSE(DexNetSdf::Create(g).ok());
}

}  // namespace
}  // namespace ngf::eval
