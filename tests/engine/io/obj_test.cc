#include "ngf/io/obj.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "testing/test_paths.h"

namespace ngf::io {
namespace {

using ::testing::HasSubstr;

TEST(ObjTest, WritesAndReadsPositionsAndTrianglesExactly) {
  TriangleMesh m;
  m.vertices = {Vec3f(0.1f, -0.2f, 0.3f), Vec3f(1.0f / 3, 2e-7f, -5.5f), Vec3f(0, 1, 0),
                Vec3f(0.123456789f, 0, 1)};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  const std::string path = ngf::testing::MakeTempDir() + "/m.obj";
  ASSERT_TRUE(WriteObj(path, m).ok());
  auto back = ReadObj(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->vertices, m.vertices);
  EXPECT_EQ(back->faces, m.faces);
}

TEST(ObjTest, ReadsTexturedFilesAsDexNetDoes) {
  // vt/vn lines skipped; a/b/c, a//c and negative indices; a quad triangulated as a fan.
  auto m = ParseObj(
      "# c\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0 1.0\nv 0 1 0\nvt 0.5 0.5\nvn 0 0 1\n"
      "usemtl m\ns off\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\nf 1 2\n",
      "t.obj");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->vertices.size(), 4u);
  ASSERT_EQ(m->faces.size(), 3u);
  EXPECT_EQ(m->faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(m->faces[1], (Triangle{0, 2, 3}));
  EXPECT_EQ(m->faces[2], (Triangle{0, 2, 3}));
}

TEST(ObjTest, RefusesBadLinesNamingTheLineAndValue) {
  struct Case {
    const char* text;
    const char* what;
  };
  const Case cases[] = {
      {"v 0 0\n", "t.obj:1: a vertex needs x y z"},
      {"v 0 a 0\n", "t.obj:1: vertex coordinate 1 is not a number: 'a'"},
      {"v 0 0 nan\n", "vertex coordinate 2 = 'nan' is not finite"},
      {"v 0 0 1e7\n", "beyond"},
      {"v 0 0 0\nf 1 2 3\n", "t.obj:2: face index 2 is outside the 1 vertices"},
      {"v 0 0 0\nf 0 1 1\n", "face entry '0' is not a vertex index"},
      {"v 0 0 0\nf -2 1 1\n", "face index -2"},
      {"v 0 0 0\nf x/1 1 1\n", "face entry 'x/1'"},
  };
  for (const Case& c : cases) {
    auto m = ParseObj(c.text, "t.obj");
    ASSERT_FALSE(m.ok()) << c.text;
    EXPECT_THAT(m.status().message(), HasSubstr(c.what)) << m.status();
  }
}

}  // namespace
}  // namespace ngf::io
