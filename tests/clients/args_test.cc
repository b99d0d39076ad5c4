// Strict flag parsing (ngf/cli/args.h): every malformed command line is refused with a message
// that names the flag and the value.
#include "ngf/cli/args.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace ngf::cli {
namespace {

const FlagSpecs kSpecs = {{"scene", IntFlag(0, 189)},
                          {"seed", IntFlag(0, kMaxFlagInteger)},
                          {"ply", StringFlag()},
                          {"json", BoolFlag()},
                          {"voxel", NumberFlag(1e-3, 0.1)},
                          {"views", IntListFlag(0, 255, 256)}};

// The error of parsing `words`, or "" when it parses.
std::string Error(const std::vector<std::string>& words, size_t positional = 0) {
  const absl::StatusOr<Args> a = Args::FromVector(words, kSpecs, positional);
  if (a.ok()) return "";
  EXPECT_EQ(a.status().code(), absl::StatusCode::kInvalidArgument);
  return std::string(a.status().message());
}

TEST(ArgsTest, ValidLinesParse) {
  const absl::StatusOr<Args> a =
      Args::FromVector({"--scene", "130", "--seed=7", "--json", "--voxel", "0.004", "--views",
                        "0,5,10-12", "--ply", "out.ply"},
                       kSpecs);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(*a->GetInt("scene", 0), 130);
  EXPECT_EQ(*a->GetInt("seed", 0), 7);
  EXPECT_TRUE(a->GetBool("json"));
  EXPECT_DOUBLE_EQ(*a->GetDouble("voxel", 0), 0.004);
  EXPECT_EQ(*a->GetIntList("views", {}), (std::vector<int>{0, 5, 10, 11, 12}));
  EXPECT_EQ(a->GetString("ply", ""), "out.ply");
  EXPECT_EQ(*a->GetInt("scene", 100), 130);
  const absl::StatusOr<Args> defaults = Args::FromVector({}, kSpecs);
  EXPECT_EQ(*defaults->GetInt("scene", 100), 100);
  EXPECT_FALSE(defaults->GetBool("json"));
  EXPECT_TRUE(Args::FromVector({"--json=false"}, kSpecs).ok());
  EXPECT_FALSE(Args::FromVector({"--json=false"}, kSpecs)->GetBool("json"));
}

TEST(ArgsTest, UnknownRepeatedAndMissingAreRefused) {
  EXPECT_NE(Error({"--frob=1"}).find("unknown flag --frob"), std::string::npos);
  EXPECT_NE(Error({"--scene", "1", "--scene", "2"}).find("--scene is given twice"),
            std::string::npos);
  // A flag whose value is missing does not take "true" (or the next flag) as its value.
  EXPECT_NE(Error({"--ply", "--json"}).find("--ply needs a value"), std::string::npos);
  EXPECT_NE(Error({"--ply"}).find("--ply needs a value"), std::string::npos);
  EXPECT_NE(Error({"--ply="}).find("--ply needs a non-empty value"), std::string::npos);
  EXPECT_NE(Error({"--json=maybe"}).find("--json is a switch"), std::string::npos);
}

TEST(ArgsTest, PositionalWordsBeyondTheCommandsAreRefused) {
  EXPECT_NE(Error({"stray"}).find("unexpected argument 'stray'"), std::string::npos);
  EXPECT_EQ(Error({"render"}, 1), "");
  EXPECT_NE(Error({"render", "more"}, 1).find("'more'"), std::string::npos);
  EXPECT_NE(Error({"--"}).find("unexpected argument '--'"), std::string::npos);
}

TEST(ArgsTest, IntegersAreExactAndRanged) {
  // 4294967396 = 2^32 + 100 must not wrap to scene 100.
  EXPECT_NE(Error({"--scene", "4294967396"}).find("--scene=4294967396 is out of range [0, 189]"),
            std::string::npos);
  EXPECT_NE(Error({"--scene", "-1"}).find("out of range"), std::string::npos);
  EXPECT_NE(Error({"--scene", "12abc"}).find("expects an integer, got '12abc'"), std::string::npos);
  EXPECT_NE(Error({"--seed", "99999999999999999999"}).find("expects an integer"),
            std::string::npos);
  EXPECT_NE(Error({"--scene", "1.5"}).find("expects an integer"), std::string::npos);
}

TEST(ArgsTest, NumbersAreFiniteAndRanged) {
  for (const char* v : {"nan", "inf", "-inf", "1e400"}) {
    EXPECT_NE(Error({"--voxel", v}).find("expects a finite number"), std::string::npos) << v;
  }
  EXPECT_NE(Error({"--voxel", "1e30"}).find("--voxel=1e30 is out of range"), std::string::npos);
  EXPECT_NE(Error({"--voxel", "0"}).find("out of range"), std::string::npos);
}

TEST(ArgsTest, ListsAreBoundedBeforeTheyAreExpanded) {
  EXPECT_NE(Error({"--views", "0-2000000000"}).find("out of range [0, 255]"), std::string::npos);
  EXPECT_NE(Error({"--views", "5-3"}).find("is empty"), std::string::npos);
  EXPECT_NE(Error({"--views", "3,,4"}).find("empty item"), std::string::npos);
  EXPECT_NE(Error({"--views", "1-x"}).find("expects an integer"), std::string::npos);
  // The item limit counts the expansion, not the text.
  const FlagSpec small = IntListFlag(0, 1000, 10);
  EXPECT_FALSE(ParseIntList("ids", "0-10", small).ok());
  EXPECT_TRUE(ParseIntList("ids", "0-9", small).ok());
  EXPECT_FALSE(ParseIntList("ids", "0-5,0-5", small).ok());
}

TEST(ArgsTest, UndeclaredTypesAreAnInternalError) {
  const absl::StatusOr<Args> a = Args::FromVector({"--ply", "x"}, kSpecs);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->GetInt("ply", 0).status().code(), absl::StatusCode::kInternal);
  EXPECT_EQ(a->GetDouble("scene", 0).status().code(), absl::StatusCode::kInternal);
}

}  // namespace
}  // namespace ngf::cli
