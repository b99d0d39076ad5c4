#include "ngf/io/sdf_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "testing/test_paths.h"

namespace ngf::io {
namespace {

using ::testing::HasSubstr;

SdfGrid SmallGrid() {
  SdfGrid g;
  g.dims = Vec3i(3, 2, 2);
  g.origin = Vec3d(-0.0123456789, 0.5, 1e-5);
  g.dx = 0.000683511;
  for (int n = 0; n < 12; ++n) g.values.push_back(RoundToSdfText(0.001 * (n - 5) / 7.0));
  g.origin = g.origin.unaryExpr([](double v) { return RoundToSdfText(v); });
  return g;
}

TEST(SdfFileTest, WritesSdfGenTextAndReadsItBackExactly) {
  const std::string dir = ngf::testing::MakeTempDir();
  const SdfGrid g = SmallGrid();
  ASSERT_TRUE(WriteSdf(dir + "/a.sdf", g).ok());
  const std::string text = ngf::testing::ReadFileBytes(dir + "/a.sdf");
  // SDFGen's layout: dims, origin, dx, then one value per line with 6 significant digits.
  EXPECT_EQ(text.substr(0, text.find('\n', text.find('\n', text.find('\n') + 1) + 1) + 1),
            "3 2 2\n-0.0123457 0.5 1e-05\n0.000683511\n");
  EXPECT_THAT(text, HasSubstr("\n-0.000714286\n"));
  auto back = ReadSdf(dir + "/a.sdf");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->dims, g.dims);
  EXPECT_EQ(back->origin, g.origin);
  EXPECT_EQ(back->dx, g.dx);
  EXPECT_EQ(back->values, g.values);
}

TEST(SdfFileTest, ParsesAnyWhitespaceAndXFastestOrder) {
  auto g = ParseSdf("2 1 2\r\n0 0 0\n 0.5\n1\t2 3\n+4\n", "t.sdf");
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->at(1, 0, 0), 2);
  EXPECT_EQ(g->at(0, 0, 1), 3);
  EXPECT_EQ(g->at(1, 0, 1), 4);
}

TEST(SdfFileTest, RefusesMalformedFilesNamingTheField) {
  struct Case {
    const char* text;
    const char* what;
  };
  const Case cases[] = {
      {"", "dims[0]"},
      {"2 2 x\n", "dims[2] must be an integer, got 'x'"},
      {"0 2 2\n0 0 0\n1\n", "dims[0] = 0"},
      {"2000 2 2\n", "dims[0] = 2000"},
      {"1024 1024 1024\n0 0 0\n1\n0\n", "exceeds"},
      {"1 1 1\n0 nan 0\n1\n0\n", "origin[1] must be finite"},
      {"1 1 1\n0 0 0\n-1\n0\n", "dx = -1"},
      {"1 1 1\n0 0 0\n0\n0\n", "dx = 0"},
      {"100 100 100\n0 0 0\n1\n0\n0\n", "need 1000000 values"},
      {"2 1 1\n0 0 0\n1\n0\n", "value 1"},
      {"2 1 1\n0 0 0\n1\n0 inf\n", "value 1 must be finite"},
      {"2 1 1\n0 0 0\n1\n0 1e999\n", "value 1 must be a number"},
      {"1 1 1\n0 0 0\n1\n0 7\n", "text after the 1 values: '7'"},
  };
  for (const Case& c : cases) {
    auto g = ParseSdf(c.text, "bad.sdf");
    ASSERT_FALSE(g.ok()) << c.text;
    EXPECT_THAT(g.status().message(), HasSubstr("bad.sdf")) << g.status();
    EXPECT_THAT(g.status().message(), HasSubstr(c.what)) << g.status();
  }
}

TEST(SdfFileTest, WriteRefusesAnInvalidGridAndKeepsTheOldFile) {
  const std::string dir = ngf::testing::MakeTempDir();
  ASSERT_TRUE(WriteSdf(dir + "/a.sdf", SmallGrid()).ok());
  SdfGrid bad = SmallGrid();
  bad.values.pop_back();
  const absl::Status st = WriteSdf(dir + "/a.sdf", bad);
  ASSERT_FALSE(st.ok());
  EXPECT_THAT(st.message(), HasSubstr("11 values for 12 nodes"));
  EXPECT_TRUE(ReadSdf(dir + "/a.sdf").ok());
  EXPECT_EQ(ReadSdf(dir + "/missing.sdf").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace ngf::io
