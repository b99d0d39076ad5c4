#include "ngf/sim/object_library.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace ngf::sim
