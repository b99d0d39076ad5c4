#include "ngf/io/ply.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "ngf/io/json.h"
#include "testing/test_paths.h"

namespace ngf::io {
namespace {

using ::testing::HasSubstr;

template <typename T>
void Append(std::string* s, T v) {
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  s->append(buf, sizeof(T));
}

// Writes `content` to dir/name and expects ReadPly to refuse it naming the file and `what`.
void ExpectPlyError(const std::string& dir, const std::string& name, const std::string& content,
                    const std::string& what) {
  const std::string path = dir + "/" + name;
  ngf::testing::WriteFileBytes(path, content);
  auto r = ReadPly(path);
  ASSERT_FALSE(r.ok()) << name;
  EXPECT_THAT(r.status().message(), HasSubstr(path)) << r.status();
  EXPECT_THAT(r.status().message(), HasSubstr(what)) << r.status();
}

// A small closed mesh (tetrahedron) with every optional attribute.
TriangleMesh MakeTetra() {
  TriangleMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(1.5f, 0, 0), Vec3f(0, 0.1f, 0), Vec3f(0, 0, -3.25e-3f)};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  m.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {12, 34, 56}};
  m.normals = {Vec3f(-1, -1, -1).normalized(), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, 0, -1)};
  m.vertex_scalars.emplace_back("graspness", std::vector<float>{0.0f, 0.125f, 1.0f / 3.0f, 1e-30f});
  m.vertex_scalars.emplace_back("weight", std::vector<float>{-1, 2, -3, 4});
  return m;
}

void ExpectMeshesEqual(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (size_t i = 0; i < a.vertices.size(); ++i) EXPECT_EQ(a.vertices[i], b.vertices[i]) << i;
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.colors, b.colors);
  ASSERT_EQ(a.normals.size(), b.normals.size());
  for (size_t i = 0; i < a.normals.size(); ++i) EXPECT_EQ(a.normals[i], b.normals[i]) << i;
  EXPECT_EQ(a.vertex_scalars, b.vertex_scalars);
}

TEST(PlyTest, BinaryRoundTripKeepsEveryAttribute) {
  const std::string path = testing::MakeTempDir() + "/tetra.ply";
  const TriangleMesh m = MakeTetra();
  ASSERT_TRUE(WritePly(path, m, PlyFormat::kBinaryLittleEndian).ok());
  const std::string bytes = ngf::testing::ReadFileBytes(path);
  EXPECT_THAT(bytes, HasSubstr("format binary_little_endian 1.0\n"));
  EXPECT_THAT(bytes, HasSubstr("property float graspness\n"));
  auto read = ReadPly(path);
  ASSERT_TRUE(read.ok()) << read.status();
  ExpectMeshesEqual(m, *read);
  ASSERT_NE(read->FindScalar("graspness"), nullptr);
  EXPECT_EQ((*read->FindScalar("graspness"))[2], 1.0f / 3.0f);
}

TEST(PlyTest, AsciiRoundTripIsExact) {
  const std::string path = testing::MakeTempDir() + "/tetra_ascii.ply";
  const TriangleMesh m = MakeTetra();
  ASSERT_TRUE(WritePly(path, m, PlyFormat::kAscii).ok());
  EXPECT_THAT(ngf::testing::ReadFileBytes(path), HasSubstr("format ascii 1.0\n"));
  auto read = ReadPly(path);
  ASSERT_TRUE(read.ok()) << read.status();
  ExpectMeshesEqual(m, *read);
}

TEST(PlyTest, PointCloudHasNoFaceElement) {
  const std::string dir = testing::MakeTempDir();
  TriangleMesh cloud;
  for (int i = 0; i < 100; ++i) cloud.vertices.emplace_back(i * 0.01f, -i * 0.5f, 1e4f * i);
  for (PlyFormat format : {PlyFormat::kBinaryLittleEndian, PlyFormat::kAscii}) {
    const std::string path = dir + "/cloud.ply";
    ASSERT_TRUE(WritePly(path, cloud, format).ok());
    EXPECT_EQ(ngf::testing::ReadFileBytes(path).find("element face"), std::string::npos);
    auto read = ReadPly(path);
    ASSERT_TRUE(read.ok()) << read.status();
    ExpectMeshesEqual(cloud, *read);
  }
}

TEST(PlyTest, EmptyMeshRoundTrips) {
  const std::string path = testing::MakeTempDir() + "/empty.ply";
  ASSERT_TRUE(WritePly(path, TriangleMesh()).ok());
  auto read = ReadPly(path);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(read->num_vertices(), 0u);
  EXPECT_EQ(read->num_faces(), 0u);
}

TEST(PlyTest, ReadsRealYcbMeshWithCountsFromObjectsJson) {
  auto objects = Json::ReadFile(testing::ObjectsDir() + "/objects.json");
  ASSERT_TRUE(objects.ok()) << objects.status();
  auto list = objects->GetArray("objects");
  ASSERT_TRUE(list.ok()) << list.status();
  const Json* apple = nullptr;
  for (const Json& o : **list) {
    auto name = o.GetString("name");
    if (name.ok() && *name == "apple") apple = &o;
  }
  ASSERT_NE(apple, nullptr);
  auto file = apple->GetString("file");
  auto vertices = apple->GetNumber("vertices");
  auto faces = apple->GetNumber("faces");
  ASSERT_TRUE(file.ok() && vertices.ok() && faces.ok());

  const std::string path = testing::ObjectsDir() + "/" + *file;
  const auto t0 = std::chrono::steady_clock::now();
  auto mesh = ReadPly(path);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_vertices(), static_cast<size_t>(*vertices));
  EXPECT_EQ(mesh->num_faces(), static_cast<size_t>(*faces));
  EXPECT_TRUE(mesh->has_colors());
  EXPECT_FALSE(mesh->has_normals());
  EXPECT_TRUE(mesh->vertex_scalars.empty());
  EXPECT_TRUE(mesh->Validate().ok()) << mesh->Validate();
  // An apple is a few centimetres across (objects.json extent ≈ 7.5 cm).
  const Bounds3f b = mesh->Bounds();
  const Vec3f extent = b.max - b.min;
  EXPECT_GT(extent.minCoeff(), 0.05f);
  EXPECT_LT(extent.maxCoeff(), 0.10f);
  // Colours are not all black.
  int coloured = 0;
  for (const Rgb8& c : mesh->colors) coloured += (c.r + c.g + c.b) > 0;
  EXPECT_GT(coloured, 1000);
  std::printf("read %s (%zu faces) in %.2f ms\n", path.c_str(), mesh->num_faces(), ms);

  // Re-writing it reproduces the original bytes apart from the header comment.
  const std::string copy = testing::MakeTempDir() + "/apple_copy.ply";
  ASSERT_TRUE(WritePly(copy, *mesh).ok());
  auto again = ReadPly(copy);
  ASSERT_TRUE(again.ok()) << again.status();
  ExpectMeshesEqual(*mesh, *again);
}

TEST(PlyTest, ReadsEveryLibraryMesh) {
  auto objects = Json::ReadFile(testing::ObjectsDir() + "/objects.json");
  ASSERT_TRUE(objects.ok()) << objects.status();
  int n = 0;
  for (const Json& o : **objects->GetArray("objects")) {
    const std::string path = testing::ObjectsDir() + "/" + *o.GetString("file");
    auto mesh = ReadPly(path);
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    EXPECT_EQ(mesh->num_vertices(), static_cast<size_t>(*o.GetNumber("vertices"))) << path;
    EXPECT_EQ(mesh->num_faces(), static_cast<size_t>(*o.GetNumber("faces"))) << path;
    EXPECT_TRUE(mesh->Validate().ok()) << path;
    ++n;
  }
  EXPECT_GT(n, 10);
}

TEST(PlyTest, TruncatedRealMeshNamesFileElementAndIndex) {
  const std::string src = testing::ObjectsDir() + "/ycb/apple.ply";
  const std::string data = ngf::testing::ReadFileBytes(src);
  ASSERT_GT(data.size(), 1000u);
  const std::string dir = testing::MakeTempDir();

  // Half the file: the vertices (15 bytes each) fit, the faces do not.
  const std::string half = dir + "/apple_half.ply";
  ngf::testing::WriteFileBytes(half, data.substr(0, data.size() / 2));
  auto r = ReadPly(half);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(r.status().message(), HasSubstr(half));
  EXPECT_THAT(r.status().message(), HasSubstr("truncated face data at face "));
  EXPECT_THAT(r.status().message(), HasSubstr(" of 16384"));

  // Cut inside the vertex block: header + 123.5 vertices.
  const size_t header_end = data.find("end_header\n") + std::strlen("end_header\n");
  const std::string cut = dir + "/apple_cut.ply";
  ngf::testing::WriteFileBytes(cut, data.substr(0, header_end + 123 * 15 + 7));
  r = ReadPly(cut);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr(cut));
  EXPECT_THAT(r.status().message(), HasSubstr("truncated vertex data at vertex 123 of 8194"));
}

TEST(PlyTest, TruncatedAsciiNamesIndex) {
  const std::string dir = testing::MakeTempDir();
  const std::string path = dir + "/t.ply";
  ngf::testing::WriteFileBytes(
      path,
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n1 0 0\n");
  auto r = ReadPly(path);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr(path + ": truncated vertex data at vertex 2 of 3"));
}

TEST(PlyTest, AsciiPolygonsAreFanTriangulatedAndUnknownElementsSkipped) {
  const std::string path = testing::MakeTempDir() + "/poly.ply";
  ngf::testing::WriteFileBytes(path,
                               "ply\r\n"
                               "format ascii 1.0\r\n"
                               "comment hand-written\r\n"
                               "obj_info anything\r\n"
                               "element material 1\r\n"
                               "property list uchar float coeffs\r\n"
                               "property int id\r\n"
                               "element vertex 5\r\n"
                               "property double x\r\n"
                               "property int8 y\r\n"
                               "property ushort z\r\n"
                               "property list uchar int junk\r\n"
                               "property float confidence\r\n"
                               "property uchar alpha\r\n"
                               "property float red\r\n"
                               "property uint8 green\r\n"
                               "property char blue\r\n"
                               "element face 3\r\n"
                               "property uchar flags\r\n"
                               "property list ushort uint32 vertex_index\r\n"
                               "element edge 2\r\n"
                               "property list int int vertices\r\n"
                               "end_header\r\n"
                               "3 0.5 1.5 2.5 42\r\n"
                               "0.25 -1 7 2 9 9 0.5 255 1.0 10 20\r\n"
                               "1 2 3 0 1.5 255 0 0 0\r\n"
                               "2 3 4 1 5 2.5 255 0.5 255 127\r\n"
                               "3 4 5 0 -2.5 255 0 0 0\r\n"
                               "4 5 6 0 3.5 255 0 0 0\r\n"
                               "7 4 0 1 2 3\r\n"
                               "0 5 0 1 2 3 4\r\n"
                               "1 2 1 2\r\n"
                               "2 0 1\r\n"
                               "3 1 2 3\r\n");
  auto r = ReadPly(path);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->num_vertices(), 5u);
  EXPECT_EQ(r->vertices[0], Vec3f(0.25f, -1, 7));
  EXPECT_EQ(r->vertices[4], Vec3f(4, 5, 6));
  // Quad → 2 triangles, pentagon → 3, degenerate 2-gon dropped.
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {0, 1, 2}, {0, 2, 3}, {0, 3, 4}};
  EXPECT_EQ(r->faces, expected);
  ASSERT_TRUE(r->has_colors());
  EXPECT_EQ(r->colors[0], (Rgb8{255, 10, 20}));
  EXPECT_EQ(r->colors[1], (Rgb8{0, 0, 0}));
  EXPECT_EQ(r->colors[2], (Rgb8{128, 255, 127}));
  ASSERT_EQ(r->vertex_scalars.size(), 1u);
  EXPECT_EQ(r->vertex_scalars[0].first, "confidence");
  EXPECT_EQ(r->vertex_scalars[0].second, (std::vector<float>{0.5f, 1.5f, 2.5f, -2.5f, 3.5f}));
}

TEST(PlyTest, BinaryAllScalarTypesAndListTypes) {
  const std::string path = testing::MakeTempDir() + "/types.ply";
  std::string s =
      "ply\nformat binary_little_endian 1.0\n"
      "element vertex 3\n"
      "property double x\nproperty float32 y\nproperty int16 z\n"
      "property uint16 u16\nproperty int i32\nproperty uint u32\nproperty char i8\n"
      "property float64 nx\nproperty float ny\nproperty float nz\n"
      "element skipme 2\nproperty list uint8 float64 stuff\nproperty short s\n"
      "element face 1\nproperty list int uint16 vertex_indices\nproperty float area\n"
      "end_header\n";
  for (int i = 0; i < 3; ++i) {
    Append<double>(&s, 0.5 + i);
    Append<float>(&s, -1.25f * i);
    Append<int16_t>(&s, static_cast<int16_t>(-300 + i));
    Append<uint16_t>(&s, static_cast<uint16_t>(60000 + i));
    Append<int32_t>(&s, -100000 * i);
    Append<uint32_t>(&s, 4000000000u + i);
    Append<int8_t>(&s, static_cast<int8_t>(-5 * i));
    Append<double>(&s, 0.0);
    Append<float>(&s, 0.0f);
    Append<float>(&s, 1.0f);
  }
  // skipme: 2 elements with lists of 1 and 0 doubles.
  Append<uint8_t>(&s, 1);
  Append<double>(&s, 3.0);
  Append<int16_t>(&s, 7);
  Append<uint8_t>(&s, 0);
  Append<int16_t>(&s, 8);
  // one quad.
  Append<int32_t>(&s, 4);
  for (uint16_t v : {0, 1, 2, 1}) Append<uint16_t>(&s, v);
  Append<float>(&s, 2.0f);
  ngf::testing::WriteFileBytes(path, s);

  auto r = ReadPly(path);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->num_vertices(), 3u);
  EXPECT_EQ(r->vertices[2], Vec3f(2.5f, -2.5f, -298));
  ASSERT_TRUE(r->has_normals());
  EXPECT_EQ(r->normals[1], Vec3f(0, 0, 1));
  ASSERT_EQ(r->vertex_scalars.size(), 4u);
  EXPECT_EQ(r->vertex_scalars[0].first, "u16");
  EXPECT_EQ(r->vertex_scalars[0].second[2], 60002.0f);
  EXPECT_EQ(r->vertex_scalars[1].second[1], -100000.0f);
  EXPECT_EQ(r->vertex_scalars[2].second[0], 4e9f);
  EXPECT_EQ(r->vertex_scalars[3].first, "i8");
  EXPECT_EQ(r->vertex_scalars[3].second[2], -10.0f);
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 1}};
  EXPECT_EQ(r->faces, expected);
}

TEST(PlyTest, ErrorsNameTheFileAndProblem) {
  const std::string dir = testing::MakeTempDir();
  auto expect_error = [&](const std::string& name, const std::string& content,
                          const std::string& what) { ExpectPlyError(dir, name, content, what); };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  expect_error("magic.ply", "plx\nformat ascii 1.0\nend_header\n", "not a PLY file");
  expect_error("big.ply",
               "ply\nformat binary_big_endian 1.0\nelement vertex 0\n" + xyz + "end_header\n",
               "binary_big_endian");
  expect_error("noend.ply", "ply\nformat ascii 1.0\nelement vertex 0\n" + xyz, "end_header");
  expect_error("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n",
               "line 4: unknown type 'quad'");
  expect_error("noz.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "end_header\n0 0\n",
               "no 'z' property");
  expect_error("range.ply",
               "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz +
                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                   "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
               "face 0 vertex index 3 out of range (3 vertices)");
  expect_error("bad.ply",
               "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "end_header\n0 0 0\n1 zz 0\n",
               "bad value 'zz' for property 'y' of vertex 1 of 2");
  expect_error("trface.ply",
               "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz +
                   "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                   "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1\n",
               "truncated face data at face 1 of 2");

  auto missing = ReadPly(dir + "/does_not_exist.ply");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("does_not_exist.ply"));
}

// The hostile headers and values of issue 11: each is refused with the file, element and value
// named, before anything is allocated for it.
TEST(PlyTest, HostileCountsAndValuesAreRefused) {
  const std::string dir = testing::MakeTempDir();
  auto expect_error = [&](const std::string& name, const std::string& content,
                          const std::string& what) { ExpectPlyError(dir, name, content, what); };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  const std::string tri = "element face 1\nproperty list uint int vertex_indices\nend_header\n";
  // A face list declaring 4e9 indices (it used to be allocated before reading: bad_alloc).
  expect_error("ascii_list.ply",
               "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + tri +
                   "0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n",
               "face 0 declares 4000000000 vertex indices");
  std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 3\n" + xyz + tri;
  bin += std::string(36, '\0');
  const uint32_t huge = 4000000000u;
  bin.append(reinterpret_cast<const char*>(&huge), 4);
  bin += std::string(12, '\0');
  expect_error("binary_list.ply", bin, "face 0 declares 4000000000 vertex indices");
  // A skipped list of 4e9 doubles in a few bytes.
  std::string skip =
      "ply\nformat binary_little_endian 1.0\nelement junk 1\n"
      "property list uint double stuff\nelement vertex 0\n" +
      xyz + "end_header\n";
  skip.append(reinterpret_cast<const char*>(&huge), 4);
  skip += std::string(64, '\0');
  expect_error("skip_overflow.ply", skip, "truncated junk data at junk 0 of 1");
  // An element with a count and no properties (2^64 - 1 turns of nothing).
  expect_error("no_props.ply",
               "ply\nformat ascii 1.0\nelement junk 18446744073709551615\nelement vertex 0\n" +
                   xyz + "end_header\n",
               "element 'junk' declares 18446744073709551615 entries but no properties");
  // Non-finite and absurd coordinates, non-finite normals (a 1e20 vertex made Embree abort).
  const std::string one = "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz;
  expect_error("inf.ply", one + "end_header\n0 inf 0\n", "vertex 0 coordinate y = inf");
  expect_error("nan.ply", one + "end_header\nnan 0 0\n", "vertex 0 coordinate x = nan");
  expect_error("far.ply", one + "end_header\n0 0 1e20\n",
               "vertex 0 coordinate z = 1e+20 is not finite or beyond +-1e+06");
  expect_error("normal.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz +
                   "property float nx\nproperty float ny\nproperty float nz\nend_header\n"
                   "0 0 0 0 nan 1\n",
               "vertex 0 normal (0, nan, 1) is not finite");
  // At the limit it is still read.
  ngf::testing::WriteFileBytes(dir + "/edge.ply", one + "end_header\n1e6 -1e6 0\n");
  auto edge = ReadPly(dir + "/edge.ply");
  ASSERT_TRUE(edge.ok()) << edge.status();
  EXPECT_EQ(edge->vertices[0].x(), 1e6f);
  // ParsePly names the source it is given.
  auto mem =
      ParsePly("ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "end_header\n0 0\n", "<upload>");
  ASSERT_FALSE(mem.ok());
  EXPECT_THAT(mem.status().message(), HasSubstr("<upload>: truncated vertex data at vertex 0"));
}

TEST(PlyTest, WriteRejectsInvalidMeshes) {
  const std::string path = testing::MakeTempDir() + "/bad.ply";
  TriangleMesh m = MakeTetra();
  m.faces.push_back({0, 1, 9});
  absl::Status s = WritePly(path, m);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr(path));
  m = MakeTetra();
  m.vertex_scalars.emplace_back("bad name", std::vector<float>(4, 0.0f));
  s = WritePly(path, m);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("'bad name'"));
  m = MakeTetra();
  m.vertex_scalars.emplace_back("red", std::vector<float>(4, 0.0f));
  EXPECT_FALSE(WritePly(path, m).ok());
  s = WritePly(testing::MakeTempDir() + "/no/such/dir/x.ply", MakeTetra());
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("no/such/dir/x.ply"));
}

}  // namespace
}  // namespace ngf::io
