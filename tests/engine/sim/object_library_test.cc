#include "ngf/sim/object_library.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "ngf/geometry/mesh_ops.h"
#include "ngf/io/ply.h"
#include "ngf/sim/scene_generator.h"
#include "sim_test_util.h"
#include "testing/test_paths.h"

namespace ngf::sim {
namespace {

TEST(ObjectLibraryTest, LoadsSplitsFromObjectsJson) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  EXPECT_EQ(lib->size(), 66);
  EXPECT_EQ(lib->IdsInSplit(ObjectSplit::kSeen).size(), 36u);
  EXPECT_EQ(lib->IdsInSplit(ObjectSplit::kSimilar).size(), 22u);
  EXPECT_EQ(lib->IdsInSplit(ObjectSplit::kNovel).size(), 8u);
  for (int id : lib->IdsInSplit(ObjectSplit::kNovel)) {
    EXPECT_EQ(lib->objects()[id].split, ObjectSplit::kNovel);
  }
}

TEST(ObjectLibraryTest, LoadsMeshWithColoursAndCentreOfMassInside) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  int apple = -1;
  for (const auto& o : lib->objects()) {
    if (o.name == "apple") apple = o.id;
  }
  ASSERT_GE(apple, 0);
  auto obj = lib->Get(apple);
  ASSERT_TRUE(obj.ok()) << obj.status();
  EXPECT_EQ((*obj)->mesh->num_faces(), 16384u);
  EXPECT_TRUE((*obj)->mesh->has_colors());
  const Bounds3f b = (*obj)->mesh->Bounds();
  EXPECT_TRUE(b.Contains((*obj)->center_of_mass_O.cast<float>()));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.Size()[k], (*obj)->info.extent_m[k], 2e-3);
  // Cached: the same object comes back.
  auto again = lib->Get(apple);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(obj->get(), again->get());
}

TEST(ObjectLibraryTest, BadInputsGiveClearErrors) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  auto bad_id = lib->Get(66);
  ASSERT_FALSE(bad_id.ok());
  EXPECT_NE(bad_id.status().message().find("66"), std::string::npos);
  EXPECT_FALSE(lib->Get(-1).ok());

  auto missing = ObjectLibrary::Load("/nonexistent/objects");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("objects.json"), std::string::npos) << missing.status();

  auto split = ParseSplit("unseen");
  ASSERT_FALSE(split.ok());
  EXPECT_NE(split.status().message().find("unseen"), std::string::npos);
}

TEST(ObjectLibraryTest, EveryLibraryMeshPassesTheObjectChecks) {
  auto lib = SharedLibrary();
  ASSERT_NE(lib, nullptr);
  for (const ObjectInfo& o : lib->objects()) {
    auto obj = lib->Get(o.id);
    ASSERT_TRUE(obj.ok()) << obj.status();
  }
}

// A folder with one objects.json and a 5 cm box mesh, for the hostile-entry tests.
class HostileObjectsJson : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir();
    std::filesystem::create_directories(dir_ + "/m");
    const TriangleMesh box = geometry::MakeBox(Vec3f(0, 0, 0), Vec3f(0.05f, 0.05f, 0.05f));
    ASSERT_TRUE(io::WritePly(dir_ + "/m/box.ply", box).ok());
  }
  std::string Load(const std::string& objects) {
    testing::WriteFileBytes(dir_ + "/objects.json", "{\"objects\": [" + objects + "]}");
    auto lib = ObjectLibrary::Load(dir_);
    if (!lib.ok()) return std::string(lib.status().message());
    for (const ObjectInfo& o : (*lib)->objects()) {
      auto obj = (*lib)->Get(o.id);
      if (!obj.ok()) return std::string(obj.status().message());
    }
    return "OK";
  }
  static std::string Entry(const std::string& name, const std::string& extra = "",
                           const std::string& file = "m/box.ply") {
    return "{\"name\": \"" + name + "\", \"file\": \"" + file + "\", \"split\": \"seen\"" + extra +
           "}";
  }
  std::string dir_;
};

TEST_F(HostileObjectsJson, NamesNeverBecomePathsUnsanitised) {
  using ::testing::HasSubstr;
  EXPECT_EQ(Load(Entry("box")), "OK");
  // A name of ../../../x wrote a grasp label cache outside the cache folder.
  EXPECT_THAT(Load(Entry("../../../escaped")), HasSubstr("objects[0]: field 'name'"));
  EXPECT_THAT(Load(Entry("a/b")), HasSubstr("field 'name'"));
  EXPECT_THAT(Load(Entry("")), HasSubstr("field 'name'"));
  EXPECT_THAT(Load(Entry("nul\\u0000byte")), HasSubstr("field 'name'"));
  EXPECT_THAT(Load(Entry("box") + ", " + Entry("box")),
              HasSubstr("objects[1]: field 'name' 'box' repeats objects[0]"));
  EXPECT_THAT(Load(Entry("box", "", "../m/box.ply")), HasSubstr("component of field 'file'"));
  EXPECT_THAT(Load(Entry("box", "", "/etc/passwd.ply")), HasSubstr("component of field 'file'"));
  EXPECT_THAT(Load(Entry("box", "", "m/box.obj")), HasSubstr("expected a relative path to a .ply"));
  EXPECT_THAT(Load(Entry("box") + "], \"objects2\": [1"), "OK");  // other fields are ignored
  EXPECT_THAT(Load("{\"name\": \"a\", \"name\": \"b\"}"), HasSubstr("duplicate object key"));
}

TEST_F(HostileObjectsJson, NumbersAreRangeChecked) {
  using ::testing::HasSubstr;
  EXPECT_EQ(Load(Entry("box",
                       ", \"mass_kg\": 0.2, \"extent_m\": [0.05, 0.05, 0.05], "
                       "\"vertices\": 8, \"faces\": 12")),
            "OK");
  EXPECT_THAT(Load(Entry("box", ", \"mass_kg\": -1")),
              HasSubstr("field 'mass_kg' is -1, expected a number in (0, 100]"));
  EXPECT_THAT(Load(Entry("box", ", \"mass_kg\": \"heavy\"")),
              HasSubstr("field 'mass_kg' is a string"));
  EXPECT_THAT(Load(Entry("box", ", \"extent_m\": [0.05, 0.05]")),
              HasSubstr("field 'extent_m' has 2 entries, expected 3"));
  EXPECT_THAT(Load(Entry("box", ", \"extent_m\": [0.05, 1e30, 0.05]")),
              HasSubstr("field 'extent_m' entry 1 is 1e+30"));
  EXPECT_THAT(Load(Entry("box", ", \"vertices\": 4294967397")),
              HasSubstr("field 'vertices' is 4294967397, expected an integer in [1, 4294967296]"));
  EXPECT_THAT(Load(Entry("box", ", \"faces\": 2.5")), HasSubstr("expected an integer"));
  // Declared counts and extent are compared with the mesh.
  EXPECT_THAT(Load(Entry("box", ", \"vertices\": 9")),
              HasSubstr("mesh has 8 vertices, objects.json says 9"));
  EXPECT_THAT(Load(Entry("box", ", \"extent_m\": [0.05, 0.05, 0.5]")),
              HasSubstr("differs from objects.json extent_m 0.5"));
  EXPECT_THAT(Load("1"), HasSubstr("objects[0]: is number, expected an object"));
}

TEST_F(HostileObjectsJson, DegenerateMeshesAreRefusedNotReplaced) {
  using ::testing::HasSubstr;
  TriangleMesh flat = geometry::MakeBox(Vec3f(0, 0, 0), Vec3f(0.05f, 0.05f, 0.05f));
  for (Triangle& f : flat.faces) f = Triangle{0, 0, 0};
  ASSERT_TRUE(io::WritePly(dir_ + "/m/zero_faces.ply", flat).ok());
  TriangleMesh point = geometry::MakeBox(Vec3f(0, 0, 0), Vec3f(0.05f, 0.05f, 0.05f));
  for (Vec3f& v : point.vertices) v = Vec3f(0.01f, 0.01f, 0.01f);
  ASSERT_TRUE(io::WritePly(dir_ + "/m/one_point.ply", point).ok());
  TriangleMesh tiny = geometry::MakeBox(Vec3f(0, 0, 0), Vec3f(5e-11f, 5e-11f, 5e-11f));
  ASSERT_TRUE(io::WritePly(dir_ + "/m/tiny.ply", tiny).ok());
  EXPECT_THAT(Load(Entry("z", "", "m/zero_faces.ply")),
              HasSubstr("zero_faces.ply (object 0 'z'): mesh is degenerate: 12 of 12 faces"));
  EXPECT_THAT(Load(Entry("p", "", "m/one_point.ply")), HasSubstr("mesh is degenerate"));
  EXPECT_THAT(Load(Entry("t", "", "m/tiny.ply")), HasSubstr("mesh is degenerate"));
  TriangleMesh huge = geometry::MakeBox(Vec3f(0, 0, 0), Vec3f(5, 0.05f, 0.05f));
  ASSERT_TRUE(io::WritePly(dir_ + "/m/huge.ply", huge).ok());
  EXPECT_THAT(Load(Entry("h", "", "m/huge.ply")), HasSubstr("is outside [0.001, 2] m on axis 0"));
  // The scene generator reports the bad object instead of placing another one.
  testing::WriteFileBytes(dir_ + "/objects.json",
                          "{\"objects\": [" + Entry("z", "", "m/zero_faces.ply") + "]}");
  auto lib = ObjectLibrary::Load(dir_);
  ASSERT_TRUE(lib.ok()) << lib.status();
  auto scene = GenerateScene(**lib, 0, ObjectSplit::kSeen, 0);
  ASSERT_FALSE(scene.ok());
  EXPECT_THAT(scene.status().message(), HasSubstr("mesh is degenerate"));
}

}  // namespace
}  // namespace ngf::sim
