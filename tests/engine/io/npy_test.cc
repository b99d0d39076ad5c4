#include "ngf/io/npy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "testing/test_paths.h"

namespace ngf::io {
namespace {

using ::testing::HasSubstr;

template <typename T>
std::vector<T> Elements(const NpyArray& a) {
  std::vector<T> v(a.bytes.size() / sizeof(T));
  if (!v.empty()) std::memcpy(v.data(), a.bytes.data(), a.bytes.size());
  return v;
}

// An npy file built by hand: magic, version, header length field, header, data.
std::string MakeNpy(int major, const std::string& header_text, const std::string& data) {
  std::string s = "\x93NUMPY";
  s.push_back(static_cast<char>(major));
  s.push_back('\0');
  const uint32_t len = static_cast<uint32_t>(header_text.size());
  s.push_back(static_cast<char>(len & 0xff));
  s.push_back(static_cast<char>((len >> 8) & 0xff));
  if (major >= 2) {
    s.push_back(static_cast<char>((len >> 16) & 0xff));
    s.push_back(static_cast<char>(len >> 24));
  }
  return s + header_text + data;
}

TEST(NpyTest, RoundTripAllWritableDtypes) {
  const std::string dir = testing::MakeTempDir();
  {
    const std::vector<float> v = {1.5f, -2.0f, 3.25f, 1e-38f, 7, 8};
    ASSERT_TRUE(WriteNpy(dir + "/f4.npy", v, {2, 3}).ok());
    auto a = ReadNpy(dir + "/f4.npy");
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_TRUE(a->Expect(NpyDtype::kFloat32, {2, 3}, "f4").ok());
    EXPECT_EQ(Elements<float>(*a), v);
    EXPECT_EQ(a->ToDouble()[2], 3.25);
  }
  {
    std::vector<double> v(4 * 4 * 4);
    for (size_t i = 0; i < v.size(); ++i) v[i] = 0.1 * static_cast<double>(i) - 3.0;
    ASSERT_TRUE(WriteNpy(dir + "/f8.npy", v, {4, 4, 4}).ok());
    auto a = ReadNpy(dir + "/f8.npy");
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_TRUE(a->Expect(NpyDtype::kFloat64, {-1, 4, 4}, "f8").ok());
    EXPECT_EQ(Elements<double>(*a), v);
    EXPECT_EQ(a->ToDouble(), v);
  }
  {
    const std::vector<int32_t> v = {-2147483647 - 1, -1, 0, 1, 2147483647};
    ASSERT_TRUE(WriteNpy(dir + "/i4.npy", v, {5}).ok());
    auto a = ReadNpy(dir + "/i4.npy");
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_TRUE(a->Expect(NpyDtype::kInt32, {5}, "i4").ok());
    EXPECT_EQ(Elements<int32_t>(*a), v);
    EXPECT_EQ(a->ToDouble()[0], -2147483648.0);
  }
  {
    const std::vector<uint8_t> v = {0, 1, 2, 127, 128, 200, 254, 255};
    ASSERT_TRUE(WriteNpy(dir + "/u1.npy", v, {2, 2, 2}).ok());
    auto a = ReadNpy(dir + "/u1.npy");
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_TRUE(a->Expect(NpyDtype::kUint8, {2, 2, 2}, "u1").ok());
    EXPECT_EQ(a->bytes, v);
  }
  {
    const std::vector<uint8_t> v = {1, 0, 0, 1};
    ASSERT_TRUE(WriteNpy(dir + "/b1.npy", v, {4}, /*as_bool=*/true).ok());
    EXPECT_THAT(ngf::testing::ReadFileBytes(dir + "/b1.npy"), HasSubstr("'descr': '|b1'"));
    auto a = ReadNpy(dir + "/b1.npy");
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_TRUE(a->Expect(NpyDtype::kBool, {4}, "b1").ok());
    EXPECT_EQ(a->bytes, v);
    EXPECT_EQ(a->ToDouble(), (std::vector<double>{1, 0, 0, 1}));
    const std::vector<uint8_t> bad = {0, 2};
    EXPECT_FALSE(WriteNpy(dir + "/b2.npy", bad, {2}, true).ok());
  }
}

TEST(NpyTest, ScalarAndEmptyShapes) {
  const std::string dir = testing::MakeTempDir();
  const std::vector<double> scalar = {42.5};
  ASSERT_TRUE(WriteNpy(dir + "/s.npy", scalar, {}).ok());
  EXPECT_THAT(ngf::testing::ReadFileBytes(dir + "/s.npy"), HasSubstr("'shape': (), }"));
  auto s = ReadNpy(dir + "/s.npy");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(s->shape.empty());
  EXPECT_EQ(s->num_elements(), 1u);
  EXPECT_EQ(s->ToDouble(), scalar);
  EXPECT_TRUE(s->Expect(NpyDtype::kFloat64, {}, "s").ok());

  ASSERT_TRUE(WriteNpy(dir + "/e.npy", absl::Span<const double>(), {0, 17}).ok());
  EXPECT_THAT(ngf::testing::ReadFileBytes(dir + "/e.npy"), HasSubstr("'shape': (0, 17), }"));
  auto e = ReadNpy(dir + "/e.npy");
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->shape, (std::vector<size_t>{0, 17}));
  EXPECT_EQ(e->num_elements(), 0u);
  EXPECT_TRUE(e->bytes.empty());
  EXPECT_TRUE(e->Expect(NpyDtype::kFloat64, {-1, 17}, "e").ok());
}

TEST(NpyTest, WritesHeaderExactlyAsNumpy) {
  const std::string dir = testing::MakeTempDir();
  const std::vector<double> eye = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  ASSERT_TRUE(WriteNpy(dir + "/k.npy", eye, {3, 3}).ok());
  const std::string bytes = ngf::testing::ReadFileBytes(dir + "/k.npy");
  // numpy.save(np.eye(3)): 128-byte prefix (header padded to a multiple of 64,
  // with 21 - len("3") spare spaces for growing the first axis), then the data.
  const std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 3), }";
  std::string expected = std::string("\x93NUMPY\x01\x00", 8) + std::string("\x76\x00", 2) + dict;
  expected.append(128 - 1 - expected.size(), ' ');
  expected += '\n';
  ASSERT_EQ(bytes.size(), 128u + 72u);
  EXPECT_EQ(bytes.substr(0, 128), expected);
  double first;
  std::memcpy(&first, bytes.data() + 128, 8);
  EXPECT_EQ(first, 1.0);

  // Every header is padded to a multiple of 64 bytes, also for long shapes.
  for (const std::vector<size_t>& shape :
       {std::vector<size_t>{}, {7}, {256, 4, 4}, {100000, 2, 1, 1, 1, 1, 1, 1, 1, 1, 1, 3}}) {
    size_t n = 1;
    for (size_t d : shape) n *= d;
    const std::vector<float> v(n, 1.0f);
    ASSERT_TRUE(WriteNpy(dir + "/p.npy", v, shape).ok());
    const std::string b = ngf::testing::ReadFileBytes(dir + "/p.npy");
    const size_t header_len = static_cast<uint8_t>(b[8]) | (static_cast<uint8_t>(b[9]) << 8);
    EXPECT_EQ((10 + header_len) % 64, 0u);
    EXPECT_EQ(b[10 + header_len - 1], '\n');
    EXPECT_EQ(b.size(), 10 + header_len + 4 * n);
  }
}

TEST(NpyTest, ReadsVersions2And3AndLenientHeaders) {
  const std::string dir = testing::MakeTempDir();
  std::string data;
  for (int32_t i : {1, 2, 3}) data.append(reinterpret_cast<const char*>(&i), 4);
  ngf::testing::WriteFileBytes(
      dir + "/v2.npy",
      MakeNpy(2, "{\"descr\": \"<i4\", \"shape\": (3,), \"fortran_order\": False}\n", data));
  ngf::testing::WriteFileBytes(
      dir + "/v3.npy",
      MakeNpy(3, "{'shape':(3 ,),'descr':'<i4','fortran_order':False,'extra':[1,(2,3)],}   \n",
              data));
  int64_t big[2] = {-5, 1LL << 40};
  ngf::testing::WriteFileBytes(
      dir + "/i8.npy", MakeNpy(1, "{'descr': '<i8', 'fortran_order': False, 'shape': (2,)}\n",
                               std::string(reinterpret_cast<const char*>(big), 16)));
  for (const char* name : {"/v2.npy", "/v3.npy"}) {
    auto a = ReadNpy(dir + name);
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_TRUE(a->Expect(NpyDtype::kInt32, {3}, name).ok());
    EXPECT_EQ(a->ToDouble(), (std::vector<double>{1, 2, 3}));
  }
  auto a = ReadNpy(dir + "/i8.npy");
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->dtype, NpyDtype::kInt64);
  EXPECT_EQ(a->ToDouble(), (std::vector<double>{-5, 1099511627776.0}));
}

TEST(NpyTest, BadFilesAreRejectedNamingFileAndField) {
  const std::string dir = testing::MakeTempDir();
  const std::string eight_doubles(64, '\0');
  auto expect_error = [&](const std::string& name, const std::string& content,
                          const std::vector<std::string>& parts) {
    const std::string path = dir + "/" + name;
    ngf::testing::WriteFileBytes(path, content);
    auto r = ReadNpy(path);
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_THAT(r.status().message(), HasSubstr(path)) << r.status();
    for (const std::string& p : parts) EXPECT_THAT(r.status().message(), HasSubstr(p));
  };
  expect_error("i2.npy",
               MakeNpy(1, "{'descr': '<i2', 'fortran_order': False, 'shape': (4,), }\n",
                       std::string(8, '\0')),
               {"'descr'", "'<i2'", "unsupported dtype"});
  expect_error("c8.npy",
               MakeNpy(1,
                       "{'descr': [('a', '<f4')], 'fortran_order': False, "
                       "'shape': (4,), }\n",
                       std::string(16, '\0')),
               {"'descr'", "structured"});
  expect_error(
      "be.npy",
      MakeNpy(1, "{'descr': '>f8', 'fortran_order': False, 'shape': (8,), }\n", eight_doubles),
      {"'descr'", "big-endian"});
  expect_error(
      "fortran.npy",
      MakeNpy(1, "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 4), }\n", eight_doubles),
      {"'fortran_order'", "True"});
  expect_error("short.npy",
               MakeNpy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 3), }\n",
                       std::string(40, '\0')),
               {"truncated npy data", "expected 72 bytes", "found 40"});
  expect_error("magic.npy", "\x93NUMPZ\x01\x00\x10\x00{}", {"bad magic"});
  expect_error("empty.npy", "", {"bad magic"});
  std::string version4 = MakeNpy(1, "{}", "");
  version4[6] = '\x04';
  expect_error("version.npy", version4, {"version 4.0"});
  expect_error("noshape.npy", MakeNpy(1, "{'descr': '<f8', 'fortran_order': False}\n", ""),
               {"'shape'"});
  expect_error("badshape.npy",
               MakeNpy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (2, -1), }\n", ""),
               {"'shape'"});
  expect_error(
      "hdr.npy",
      MakeNpy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", "").substr(0, 30),
      {"truncated npy header"});

  // Fortran order is harmless (and accepted) for arrays with one non-unit extent.
  ngf::testing::WriteFileBytes(
      dir + "/f1.npy",
      MakeNpy(1, "{'descr': '<f8', 'fortran_order': True, 'shape': (8, 1), }\n", eight_doubles));
  EXPECT_TRUE(ReadNpy(dir + "/f1.npy").ok());

  auto missing = ReadNpy(dir + "/missing.npy");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr(dir + "/missing.npy"));
}

TEST(NpyTest, ExpectMessages) {
  NpyArray a;
  a.dtype = NpyDtype::kFloat32;
  a.shape = {255, 4, 4};
  a.bytes.resize(255 * 16 * 4);
  EXPECT_EQ(a.Expect(NpyDtype::kFloat64, {256, 4, 4}, "camera_poses.npy").message(),
            "camera_poses.npy: expected dtype float64, found float32");
  EXPECT_EQ(a.Expect(NpyDtype::kFloat32, {256, 4, 4}, "camera_poses.npy").message(),
            "camera_poses.npy: expected shape (256,4,4), found (255,4,4)");
  EXPECT_EQ(a.ExpectShape({-1, 4}, "x.npy").message(),
            "x.npy: expected shape (*,4), found (255,4,4)");
  EXPECT_TRUE(a.ExpectShape({-1, 4, 4}, "x.npy").ok());
  a.shape = {3};
  EXPECT_EQ(a.ExpectShape({}, "y").message(), "y: expected shape (), found (3,)");
  EXPECT_STREQ(NpyDtypeName(NpyDtype::kBool), "bool");
  EXPECT_STREQ(NpyDtypeName(NpyDtype::kInt64), "int64");
}

TEST(NpyTest, WriteRejectsSizeMismatch) {
  const std::string dir = testing::MakeTempDir();
  const std::vector<float> v(5, 0.0f);
  absl::Status s = WriteNpy(dir + "/m.npy", v, {2, 3});
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("m.npy"));
  EXPECT_THAT(s.message(), HasSubstr("(2,3)"));
  NpyArray a;
  a.dtype = NpyDtype::kInt32;
  a.shape = {2};
  a.bytes.resize(7);
  EXPECT_FALSE(WriteNpy(dir + "/a.npy", a).ok());
  a.bytes.resize(8);
  EXPECT_TRUE(WriteNpy(dir + "/a.npy", a).ok());
}

}  // namespace
}  // namespace ngf::io
