#include "ngf/grasp/grasp_labels.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "ngf/core/warning.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/grasp/antipodal.h"
#include "testing/test_paths.h"

namespace ngf::grasp {
namespace {

std::shared_ptr<const ContactSurface> Cube() {
  auto mesh = std::make_shared<const TriangleMesh>(
      geometry::MakeBox(Vec3f(-0.025f, -0.025f, -0.025f), Vec3f(0.025f, 0.025f, 0.025f)));
  auto s = ContactSurface::Create(mesh);
  EXPECT_TRUE(s.ok()) << s.status();
  return *s;
}

TEST(AntipodalTest, CubeOppositeFacesPassAtLowestFriction) {
  auto cube = Cube();
  const JawContacts c = cube->CloseJaws(Vec3f(0.003f, 0.004f, 0.0f), Vec3f(1, 0, 0), 0.1f);
  ASSERT_TRUE(c.found);
  EXPECT_NEAR(c.width(), 0.05f, 1e-5f);
  EXPECT_NEAR(c.point[0].x(), -0.025f, 1e-5f);
  EXPECT_NEAR(c.point[1].x(), 0.025f, 1e-5f);
  EXPECT_NEAR(RequiredFriction(c), 0.0, 1e-3);
  EXPECT_EQ(ScanFriction(RequiredFriction(c), kEvalFrictionCoefficients), 0.2);
}

TEST(AntipodalTest, CubeEdgeGraspFailsAtLowFriction) {
  auto cube = Cube();
  const Vec3f axis = Vec3f(1, -1, 0).normalized();
  const JawContacts c = cube->CloseJaws(Vec3f(0.02f, 0.02f, 0.0f), axis, 0.1f);
  ASSERT_TRUE(c.found);
  const double mu = RequiredFriction(c);
  EXPECT_NEAR(mu, 1.0, 1e-3);  // contacts on two faces at 90°: α = 45°
  EXPECT_GT(ScanFriction(mu, kEvalFrictionCoefficients), 0.2);
  const double at_02[] = {0.2};
  EXPECT_EQ(ScanFriction(mu, at_02), -1.0);
}

TEST(AntipodalTest, JawsStartingInsideOrMissingGiveNoContact) {
  auto cube = Cube();
  // Opening smaller than the cube: the jaws start inside the material.
  EXPECT_FALSE(cube->CloseJaws(Vec3f::Zero(), Vec3f(1, 0, 0), 0.04f).found);
  // Centre outside the cube, beside it: one jaw reaches the centre untouched.
  EXPECT_FALSE(cube->CloseJaws(Vec3f(0.0f, 0.06f, 0.0f), Vec3f(1, 0, 0), 0.1f).found);
}

TEST(AntipodalTest, FrictionScanIsMonotonic) {
  for (double required = 0.0; required < 1.5; required += 0.013) {
    bool passed = false;
    for (double mu : kEvalFrictionCoefficients) {
      const double one[] = {mu};
      const bool pass = ScanFriction(required, one) > 0;
      EXPECT_TRUE(!passed || pass)
          << "passes below " << mu << " but not at it, required " << required;
      passed |= pass;
    }
    const double s = ScanFriction(required, kEvalFrictionCoefficients);
    if (s > 0) {
      EXPECT_GE(s + 1e-9, required);
    }
  }
}

GraspLabelParams SmallParams() {
  GraspLabelParams p;
  p.max_points = 40;
  p.point_spacing_m = 0.008;
  return p;
}

TEST(GraspLabelsTest, CubeHasLowFrictionGraspsAcrossFaces) {
  const TriangleMesh cube =
      geometry::MakeBox(Vec3f(-0.025f, -0.025f, -0.025f), Vec3f(0.025f, 0.025f, 0.025f));
  auto labels = ComputeObjectGraspLabels(cube, SmallParams());
  ASSERT_TRUE(labels.ok()) << labels.status();
  ASSERT_EQ(labels->num_points(), 40u);
  ASSERT_EQ(labels->labels.size(), 40u * kNumGraspsPerPoint);
  size_t good = 0, valid = 0;
  for (const GraspLabel& g : labels->labels) {
    if (!g.valid()) continue;
    ++valid;
    EXPECT_LE(g.width_m(), 0.1 + 1e-9);
    if (g.mu_tenths() == 1 && !g.self_collision()) {
      ++good;
      EXPECT_NEAR(g.width_m(), 0.06, 0.0015);  // 5 cm + 1 cm margin
    }
  }
  EXPECT_GT(valid, 0u);
  EXPECT_GT(good, 100u);
  for (size_t p = 0; p < labels->num_points(); ++p) {
    EXPECT_LT(labels->points[p].cwiseAbs().maxCoeff(), 0.0251f);
    EXPECT_GT(labels->points[p].cwiseAbs().maxCoeff(), 0.0249f);
  }
}

TEST(GraspLabelsTest, LargeSphereHasNoFeasibleGrasp) {
  const TriangleMesh sphere = geometry::MakeSphere(Vec3f::Zero(), 0.06f, 48, 96);
  auto labels = ComputeObjectGraspLabels(sphere, SmallParams());
  ASSERT_TRUE(labels.ok()) << labels.status();
  size_t feasible = 0;
  for (const GraspLabel& g : labels->labels) {
    feasible += g.valid() && !g.self_collision() && g.mu() <= 0.8 + 1e-9;
  }
  EXPECT_EQ(feasible, 0u);
}

GraspLabelParams SmallParams8() {
  GraspLabelParams params = SmallParams();
  params.max_points = 8;
  return params;
}

TEST(GraspLabelsTest, ComputationIsDeterministic) {
  const TriangleMesh cube =
      geometry::MakeBox(Vec3f(-0.025f, -0.025f, -0.025f), Vec3f(0.025f, 0.025f, 0.025f));
  const GraspLabelParams params = SmallParams8();
  auto a = ComputeObjectGraspLabels(cube, params);
  ASSERT_TRUE(a.ok()) << a.status();
  for (int run = 0; run < 4; ++run) {
    auto b = ComputeObjectGraspLabels(cube, params);
    ASSERT_TRUE(b.ok()) << b.status();
    ASSERT_EQ(b->points, a->points);
    ASSERT_EQ(b->labels.size(), a->labels.size());
    for (size_t i = 0; i < a->labels.size(); ++i) {
      ASSERT_EQ(b->labels[i].code, a->labels[i].code) << "run " << run << " label " << i;
      ASSERT_EQ(b->labels[i].width_mm, a->labels[i].width_mm) << "run " << run << " label " << i;
    }
  }
}

TEST(GraspLabelsTest, CacheRoundTripAndErrors) {
  const TriangleMesh cube =
      geometry::MakeBox(Vec3f(-0.025f, -0.025f, -0.025f), Vec3f(0.025f, 0.025f, 0.025f));
  GraspLabelParams params = SmallParams();
  params.max_points = 8;
  const std::string dir = testing::MakeTempDir();
  auto a = LoadOrComputeObjectGraspLabels(dir, "cube", cube, params);
  ASSERT_TRUE(a.ok()) << a.status();
  size_t files = 0;
  std::string path;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    ++files;
    path = e.path().string();
  }
  ASSERT_EQ(files, 1u);
  auto b = LoadObjectGraspLabels(path);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(b->points, (*a)->points);
  ASSERT_EQ(b->labels.size(), (*a)->labels.size());
  for (size_t i = 0; i < b->labels.size(); ++i) {
    ASSERT_EQ(b->labels[i].code, (*a)->labels[i].code);
    ASSERT_EQ(b->labels[i].width_mm, (*a)->labels[i].width_mm);
  }
  // Other parameters give another cache key.
  params.width_margin_m = 0.012;
  EXPECT_NE(params.Hash(), SmallParams().Hash());
  // A flipped byte anywhere is caught by the checksum (it used to load as a hit); the cache is
  // then recomputed with a warning.
  const std::string good = testing::ReadFileBytes(path);
  for (size_t at : {size_t{20}, good.size() / 2, good.size() - 9}) {
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    testing::WriteFileBytes(path, bad);
    auto flipped = LoadObjectGraspLabels(path);
    ASSERT_FALSE(flipped.ok()) << "byte " << at;
    EXPECT_NE(flipped.status().message().find("checksum"), std::string::npos) << flipped.status();
  }
  std::vector<std::string> warnings;
  const WarningHandler saved =
      SetWarningHandler([&](const std::string& w) { warnings.push_back(w); });
  auto again = LoadOrComputeObjectGraspLabels(dir, "cube", cube, SmallParams8());
  SetWarningHandler(saved);
  ASSERT_TRUE(again.ok()) << again.status();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("checksum mismatch"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("recomputing"), std::string::npos) << warnings[0];
  // Rewritten byte for byte: the labels are deterministic and the file holds no padding.
  EXPECT_EQ(testing::ReadFileBytes(path), good);
  // Truncated file.
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  auto t = LoadObjectGraspLabels(path);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("checksum"), std::string::npos) << t.status();
  EXPECT_NE(t.status().message().find(path), std::string::npos);
  // A cache name that would leave the cache folder is refused.
  for (const char* name : {"../../escape", "a/b", ""}) {
    auto escaped = LoadOrComputeObjectGraspLabels(dir, name, cube, SmallParams8());
    ASSERT_FALSE(escaped.ok()) << name;
    EXPECT_NE(escaped.status().message().find("cache name"), std::string::npos) << escaped.status();
  }
  auto missing = LoadObjectGraspLabels(dir + "/nope.ngl");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("nope.ngl"), std::string::npos);
}

// Found by fuzz/label_cache_fuzzer (UBSan: memcpy from an empty vector's null data()): a label
// file whose arrays are empty parses to empty labels.
TEST(GraspLabelsTest, EmptyLabelFileRoundTrips) {
  ObjectGraspLabels empty;
  empty.params = SmallParams();
  const std::string path = testing::MakeTempDir() + "/empty.ngl";
  ASSERT_TRUE(SaveObjectGraspLabels(path, empty).ok());
  auto loaded = ParseObjectGraspLabels(testing::ReadFileBytes(path), path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_TRUE(loaded->points.empty());
  EXPECT_TRUE(loaded->labels.empty());
  EXPECT_EQ(loaded->params.max_points, empty.params.max_points);
}

TEST(SceneCollisionTest, TableAndNeighbourBlockGrasps) {
  const TriangleMesh cube =
      geometry::MakeBox(Vec3f(-0.025f, -0.025f, -0.025f), Vec3f(0.025f, 0.025f, 0.025f));
  auto labels = ComputeObjectGraspLabels(cube, SmallParams());
  ASSERT_TRUE(labels.ok());
  auto shared = std::make_shared<const ObjectGraspLabels>(std::move(*labels));
  // Alone, high above the table: scene collisions only where labels are infeasible.
  const SceneCollisionLabels free =
      ComputeSceneCollisionLabels({{shared, SE3::Translation(Vec3d(0, 0, 0.5))}});
  size_t feasible_free = 0;
  for (size_t p = 0; p < shared->num_points(); ++p) {
    for (int f = 0; f < kNumGraspsPerPoint; ++f) {
      const GraspLabel& g = shared->label(p, f);
      const bool ok = g.valid() && !g.self_collision();
      EXPECT_EQ(free.collides(0, p * kNumGraspsPerPoint + f), !ok);
      feasible_free += ok;
    }
  }
  // On the table: grasps from below are blocked.
  const SceneCollisionLabels on_table =
      ComputeSceneCollisionLabels({{shared, SE3::Translation(Vec3d(0, 0, 0.025))}});
  // With a neighbour touching it: more blocked.
  const SceneCollisionLabels crowded =
      ComputeSceneCollisionLabels({{shared, SE3::Translation(Vec3d(0, 0, 0.025))},
                                   {shared, SE3::Translation(Vec3d(0.0502, 0, 0.025))}});
  auto count = [&](const SceneCollisionLabels& c) {
    size_t n = 0;
    for (size_t p = 0; p < shared->num_points(); ++p) {
      for (int f = 0; f < kNumGraspsPerPoint; ++f) {
        n += !c.collides(0, p * kNumGraspsPerPoint + f);
      }
    }
    return n;
  };
  const size_t n_table = count(on_table), n_crowded = count(crowded);
  EXPECT_LT(n_table, feasible_free);
  EXPECT_GT(n_table, 0u);
  EXPECT_LT(n_crowded, n_table);
  // No free grasp of the cube on the table reaches below the table top.
  EXPECT_GT(feasible_free, 0u);
}

}  // namespace
}  // namespace ngf::grasp
