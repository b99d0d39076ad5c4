#include "ngf/sim/scene_generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "ngf/geometry/ray_caster.h"
#include "sim_test_util.h"

namespace ngf::sim {
namespace {

std::vector<Vec3f> PosedVertices(const LibraryObject& obj, const SE3& T) {
  std::vector<Vec3f> out;
  for (const Vec3f& v : obj.mesh->vertices) out.push_back((T * v.cast<double>()).cast<float>());
  return out;
}

TEST(SceneGeneratorTest, DeterministicInIdSplitAndSeed) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  auto a = GenerateScene(*lib, 101, 7);
  auto b = GenerateScene(*lib, 101, 7);
  auto c = GenerateScene(*lib, 101, 8);
  auto d = GenerateScene(*lib, 102, 7);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok() && d.ok()) << a.status();
  ASSERT_EQ(a->objects.size(), b->objects.size());
  for (size_t i = 0; i < a->objects.size(); ++i) {
    EXPECT_EQ(a->objects[i].object_id, b->objects[i].object_id);
    EXPECT_EQ(a->objects[i].T_W_O.MaxAbsDiff(b->objects[i].T_W_O), 0.0);
  }
  auto differs = [](const SimScene& x, const SimScene& y) {
    if (x.objects.size() != y.objects.size()) return true;
    for (size_t i = 0; i < x.objects.size(); ++i) {
      if (x.objects[i].object_id != y.objects[i].object_id ||
          x.objects[i].T_W_O.MaxAbsDiff(y.objects[i].T_W_O) > 1e-6) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(differs(*a, *c));
  EXPECT_TRUE(differs(*a, *d));
}

TEST(SceneGeneratorTest, ObjectsOfSplitInsideAreaAboveTable) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  for (int id : {0, 99, 100, 135, 170}) {
    auto scene = GenerateScene(*lib, id, 0);
    ASSERT_TRUE(scene.ok()) << scene.status();
    const ObjectSplit split = *SplitForScene(id);
    const int available = static_cast<int>(lib->IdsInSplit(split).size());
    EXPECT_GE(static_cast<int>(scene->objects.size()), std::min(5, available)) << "scene " << id;
    EXPECT_LE(scene->objects.size(), 10u);
    std::set<int> ids;
    for (const SceneObject& o : scene->objects) {
      EXPECT_TRUE(ids.insert(o.object_id).second) << "duplicate object in scene " << id;
      auto obj = lib->Get(o.object_id);
      ASSERT_TRUE(obj.ok());
      EXPECT_EQ((*obj)->info.split, split);
      const Vec3d com = o.T_W_O * (*obj)->center_of_mass_O;
      EXPECT_LE(std::abs(com.x()), 0.2 + 1e-9);
      EXPECT_LE(std::abs(com.y()), 0.2 + 1e-9);
      float zmin = 1e9f;
      for (const Vec3f& v : PosedVertices(**obj, o.T_W_O)) zmin = std::min(zmin, v.z());
      EXPECT_GE(zmin, -1e-5f) << "object below the table in scene " << id;
    }
  }
}

// No surface of one object crosses another's: every edge of every object is
// tested as a segment against the other objects (independent of the
// generator's own check: brute-force over pairs with bounding-box culling).
TEST(SceneGeneratorTest, NoInterpenetration) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  for (int id : {100, 105, 110, 131, 161}) {
    auto scene = GenerateScene(*lib, id, 0);
    ASSERT_TRUE(scene.ok()) << scene.status();
    const auto& objs = scene->objects;
    for (size_t i = 0; i < objs.size(); ++i) {
      auto oi = *lib->Get(objs[i].object_id);
      const auto vi = PosedVertices(*oi, objs[i].T_W_O);
      Bounds3f bi;
      for (const Vec3f& v : vi) bi.Extend(v);
      for (size_t j = 0; j < objs.size(); ++j) {
        if (i == j) continue;
        auto oj = *lib->Get(objs[j].object_id);
        auto scene_j = geometry::RayScene::Build({{oj->shape, objs[j].T_W_O, 0}});
        ASSERT_TRUE(scene_j.ok());
        if (!(*scene_j)->bounds().Overlaps(bi)) continue;
        std::vector<Vec3f> origins, dirs;
        for (const Triangle& f : oi->mesh->faces) {
          for (int k = 0; k < 3; ++k) {
            origins.push_back(vi[f[k]]);
            dirs.push_back(vi[f[(k + 1) % 3]] - vi[f[k]]);
          }
        }
        std::vector<uint8_t> occ;
        (*scene_j)->Occluded(origins, dirs, &occ, 0.0f, 1.0f);
        const size_t crossings = std::count(occ.begin(), occ.end(), 1);
        EXPECT_EQ(crossings, 0u) << "scene " << id << ": object " << objs[i].object_id
                                 << " crosses object " << objs[j].object_id;
      }
    }
  }
}

// Over the test-seen scenes, objects touch each other and some rest on others.
TEST(SceneGeneratorTest, TouchingObjectsAndPilesOccur) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  int touching_pairs = 0, stacked = 0, objects = 0;
  for (int id = 100; id < 110; ++id) {
    auto scene = GenerateScene(*lib, id, 0);
    ASSERT_TRUE(scene.ok()) << scene.status();
    const auto& objs = scene->objects;
    objects += objs.size();
    for (size_t i = 0; i < objs.size(); ++i) {
      auto oi = *lib->Get(objs[i].object_id);
      const auto vi = PosedVertices(*oi, objs[i].T_W_O);
      float zmin = 1e9f;
      for (const Vec3f& v : vi) zmin = std::min(zmin, v.z());
      if (zmin > 0.005f) ++stacked;
      for (size_t j = i + 1; j < objs.size(); ++j) {
        auto oj = *lib->Get(objs[j].object_id);
        auto sj = geometry::RayScene::Build({{oj->shape, objs[j].T_W_O, 0}});
        ASSERT_TRUE(sj.ok());
        geometry::ClosestPoints cp;
        (*sj)->ComputeClosestPoints(vi, &cp, 0.01f);
        const float gap = *std::min_element(cp.distance.begin(), cp.distance.end());
        if (gap < 1e-3f) ++touching_pairs;
      }
    }
  }
  EXPECT_GE(touching_pairs, 10) << "of " << objects << " objects";
  EXPECT_GE(stacked, 3) << "of " << objects << " objects";
}

TEST(SceneGeneratorTest, SettledPoseIsStable) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  auto obj = lib->Get(0);
  ASSERT_TRUE(obj.ok());
  const Mat3d R =
      SettleOnPlane(**obj, Eigen::AngleAxisd(0.9, Vec3d(1, 1, 0).normalized()).toRotationMatrix());
  EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
  // Settling again from the settled pose does not move it.
  const Mat3d R2 = SettleOnPlane(**obj, R);
  EXPECT_LT((R2 - R).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SceneGeneratorTest, RejectsOutOfRangeIdsAndBadConfig) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  auto bad = GenerateScene(*lib, 190, 0);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("190"), std::string::npos);
  EXPECT_FALSE(GenerateScene(*lib, -1, ObjectSplit::kSeen, 0).ok());
  SceneGeneratorConfig cfg;
  cfg.min_objects = 6;
  cfg.max_objects = 5;
  auto badcfg = GenerateScene(*lib, 100, 0, cfg);
  ASSERT_FALSE(badcfg.ok());
  EXPECT_NE(badcfg.status().message().find("min_objects"), std::string::npos);
  EXPECT_EQ(*ScenePartition(120), "test_seen");
  EXPECT_EQ(*ScenePartition(5), "train");
  EXPECT_EQ(*SplitForScene(140), ObjectSplit::kSimilar);
  EXPECT_EQ(*SplitForScene(189), ObjectSplit::kNovel);
}

}  // namespace
}  // namespace ngf::sim
