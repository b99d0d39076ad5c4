#include "ngf/io/json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "testing/test_paths.h"

namespace ngf::io {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(std::string_view text) {
  auto r = Json::Parse(text);
  if (r.ok()) return "OK";
  return std::string(r.status().message());
}

TEST(JsonTest, ParsesObjectsJson) {
  auto json = Json::ReadFile(testing::ObjectsDir() + "/objects.json");
  ASSERT_TRUE(json.ok()) << json.status();
  EXPECT_EQ(*json->GetString("units"), "metres");
  auto objects = json->GetArray("objects");
  ASSERT_TRUE(objects.ok()) << objects.status();
  ASSERT_GT((*objects)->size(), 10u);
  for (const Json& o : **objects) {
    ASSERT_TRUE(o.GetString("name").ok());
    ASSERT_TRUE(o.GetString("file").ok());
    auto v = o.GetNumber("vertices");
    ASSERT_TRUE(v.ok());
    EXPECT_EQ(*v, std::floor(*v));
    auto extent = o.GetArray("extent_m");
    ASSERT_TRUE(extent.ok());
    EXPECT_EQ((*extent)->size(), 3u);
  }
  // Re-dumping and re-parsing gives the same value.
  auto again = Json::Parse(json->Dump(1));
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(*again, *json);
}

Json MakeSample() {
  Json j;
  j["name"] = "cup \"A\"\n\ttab";
  j["count"] = 3;
  j["big"] = int64_t{1} << 40;
  j["ratio"] = 0.1;
  j["third"] = 1.0 / 3.0;
  j["neg"] = -2.5e-7;
  j["flag"] = true;
  j["off"] = false;
  j["none"] = nullptr;
  j["list"] = Json::Array{1, 2.5, "x", Json::Array{}, Json::Object{}};
  j["nested"]["deep"]["value"] = -7;
  j["unicode"] = "\xc3\xa9\xf0\x9f\x98\x80";
  return j;
}

TEST(JsonTest, DumpCompactAndPrettyRoundTrip) {
  const Json j = MakeSample();
  const std::string compact = j.Dump();
  EXPECT_EQ(compact,
            "{\"big\":1099511627776,\"count\":3,\"flag\":true,\"list\":[1,2.5,\"x\",[],{}],"
            "\"name\":\"cup \\\"A\\\"\\n\\ttab\",\"neg\":-2.5e-07,\"nested\":{\"deep\":{\"value\":"
            "-7}},\"none\":null,\"off\":false,\"ratio\":0.1,\"third\":0.3333333333333333,"
            "\"unicode\":\"\xc3\xa9\xf0\x9f\x98\x80\"}");
  auto back = Json::Parse(compact);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, j);
  EXPECT_EQ(back->Find("third")->as_number(), 1.0 / 3.0);

  const std::string pretty = j.Dump(2);
  EXPECT_THAT(pretty, HasSubstr("{\n  \"big\": 1099511627776,\n  \"count\": 3,\n"));
  EXPECT_THAT(pretty,
              HasSubstr("  \"list\": [\n    1,\n    2.5,\n    \"x\",\n    [],\n    {}\n  ],"));
  EXPECT_THAT(pretty,
              HasSubstr("  \"nested\": {\n    \"deep\": {\n      \"value\": -7\n    }\n  },"));
  auto back2 = Json::Parse(pretty);
  ASSERT_TRUE(back2.ok()) << back2.status();
  EXPECT_EQ(*back2, j);
  EXPECT_EQ(Json().Dump(2), "null");
  EXPECT_EQ(Json(Json::Array{}).Dump(2), "[]");
}

TEST(JsonTest, NumbersPrintIntegersPlainAndDoublesRoundTrip) {
  EXPECT_EQ(Json(3).Dump(), "3");
  EXPECT_EQ(Json(3.0).Dump(), "3");
  EXPECT_EQ(Json(-0.0).Dump(), "0");
  EXPECT_EQ(Json(-12345678901234.0).Dump(), "-12345678901234");
  EXPECT_EQ(Json(0.5).Dump(), "0.5");
  EXPECT_EQ(Json(0.1).Dump(), "0.1");
  EXPECT_EQ(Json(1e20).Dump(), "1e+20");
  EXPECT_EQ(Json(9007199254740992.0).Dump(), "9007199254740992");
  EXPECT_EQ(Json(std::nan("")).Dump(), "null");
  EXPECT_EQ(Json(std::numeric_limits<double>::infinity()).Dump(), "null");
  EXPECT_EQ(Json(size_t{17}).Dump(), "17");
  EXPECT_EQ(Json(2.5f).Dump(), "2.5");
  EXPECT_EQ(Json(std::string_view("sv")).Dump(), "\"sv\"");
  for (double x : {0.1 + 0.2, M_PI, 1e-300, 5e-324, 1.7976931348623157e308,
                   -2.2250738585072014e-308, 123456.789e3, 0.0001220703125}) {
    auto back = Json::Parse(Json(x).Dump());
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back->as_number(), x) << Json(x).Dump();
  }
  EXPECT_EQ(Json::Parse("-0.0e+0")->as_number(), 0.0);
  EXPECT_EQ(Json::Parse("1E2")->as_number(), 100.0);
  EXPECT_EQ(Json::Parse("1e-400")->as_number(), 0.0);
}

TEST(JsonTest, StringEscapesAndUnicode) {
  auto s = Json::Parse(R"("a\"b\\c\/d\b\f\n\r\t\u0041\u00e9\u20ac\ud83d\ude00")");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->as_string(), "a\"b\\c/d\b\f\n\r\tA\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80");
  EXPECT_EQ(Json(std::string("\x01\x1f", 2)).Dump(), "\"\\u0001\\u001f\"");
  auto back = Json::Parse(Json(s->as_string()).Dump());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, *s);
}

// Syntax errors come from nlohmann-json's parser, located where its lexer stopped (just past
// the offending token).
TEST(JsonTest, ErrorsGiveLineAndColumn) {
  const auto starts = [](std::string_view text, std::string_view prefix, std::string_view what) {
    const std::string e = ErrorOf(text);
    EXPECT_EQ(e.substr(0, prefix.size()), prefix) << text << " -> " << e;
    EXPECT_THAT(e, HasSubstr(what)) << text;
  };
  starts("{\"a\": 1,\n  \"b\": }", "line 2, column 8: ", "unexpected '}'");
  starts("[1, 2,]", "line 1, column 7: ", "unexpected ']'");  // trailing comma
  starts("{\"a\": 1,}", "line 1, column 9: ", "expected string literal");
  starts("[1 2]", "line 1, column 4: ", "expected ']'");
  starts("{\"a\" 1}", "line 1, column 6: ", "expected ':'");
  starts("\n\n  012", "line 3, column 5: ", "expected end of input");  // leading zero
  starts("1 2", "line 1, column 3: ", "expected end of input");
  starts("\"abc", "line 1, column 5: ", "missing closing quote");
  // nlohmann counts the raw newline as the start of line 2 (column 0).
  starts("\"a\nb\"", "line 2, column 0: ", "control character U+000A");
  starts("\"\\x\"", "line 1, column 3: ", "forbidden character after backslash");
  starts("\"\\ud800\"", "line 1, column 8: ", "surrogate U+D800..U+DBFF must be followed");
  starts("\"\\udc00\"", "line 1, column 7: ", "surrogate U+DC00..U+DFFF must follow");
  starts("\"\xff\"", "line 1, column 2: ", "ill-formed UTF-8 byte");
  starts("tru", "line 1, column 4: ", "invalid literal");
  starts("NaN", "line 1, column 1: ", "invalid literal");  // nlohmann reads no further
  starts("Infinity", "line 1, column 1: ", "invalid literal");
  starts("-", "line 1, column 2: ", "expected digit after '-'");
  starts("1.", "line 1, column 3: ", "expected digit after '.'");
  starts("1e+", "line 1, column 4: ", "expected digit after exponent sign");
  EXPECT_EQ(ErrorOf("1e999"), "at /: number overflow parsing '1e999'");
  EXPECT_EQ(ErrorOf("{\"a\": [0, -1e309]}"), "at /a/1: number overflow parsing '-1e309'");
  starts("", "line 1, column 1: ", "unexpected end of input");
  starts("// c\n1", "line 1, column 1: ", "invalid literal");  // no comments
  EXPECT_EQ(ErrorOf(std::string("1\0xyz", 5)), "line 1, column 2: byte 0x00 in JSON text");
  // What nlohmann does not check: duplicate keys (with where the object is), depth.
  EXPECT_EQ(ErrorOf("{\"k\":1,\n\"k\":2}"), "duplicate object key \"k\" in the object at /");
  EXPECT_EQ(ErrorOf(R"({"objects": [{"name": "a"}, {"name": "b", "name": "c"}]})"),
            "duplicate object key \"name\" in the object at /objects/1");
  EXPECT_THAT(ErrorOf(std::string(1000, '[')), HasSubstr("nesting deeper than 512 levels"));
  EXPECT_EQ(ErrorOf(std::string(512, '[') + std::string(512, ']')), "OK");
  EXPECT_THAT(ErrorOf(std::string(513, '[') + std::string(513, ']')),
              HasSubstr("nesting deeper than 512 levels"));
}

TEST(JsonTest, IntegersStayExact) {
  // 2^53 + 1 and the 64-bit extremes do not survive a double; they survive here.
  auto j = Json::Parse(
      R"({"a": 9007199254740993, "min": -9223372036854775808, "max": 18446744073709551615,
          "f": 9007199254740993.0, "e": 1e3, "half": 2.5, "neg": -1})");
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_TRUE(j->Find("a")->is_integer());
  EXPECT_FALSE(j->Find("f")->is_integer());
  EXPECT_EQ(j->Find("a")->Dump(), "9007199254740993");
  EXPECT_EQ(j->Find("min")->Dump(), "-9223372036854775808");
  EXPECT_EQ(j->Find("max")->Dump(), "18446744073709551615");
  EXPECT_EQ(*j->GetInt64("a", 0, std::numeric_limits<int64_t>::max()), 9007199254740993);
  EXPECT_EQ(*j->GetInt64("min", std::numeric_limits<int64_t>::min(), 0),
            std::numeric_limits<int64_t>::min());
  EXPECT_EQ(*j->GetInt64("e", 0, 5000), 1000);  // an integral double below 2^53
  EXPECT_EQ(j->GetInt64("max", 0, std::numeric_limits<int64_t>::max()).status().message(),
            "field 'max' is 18446744073709551615, expected an integer in [0, "
            "9223372036854775807]");
  EXPECT_EQ(j->GetInt64("half", 0, 10).status().message(),
            "field 'half' is 2.5, expected an integer");
  EXPECT_EQ(j->GetInt64("neg", 0, 10).status().message(),
            "field 'neg' is -1, expected an integer in [0, 10]");
  EXPECT_EQ(j->GetInt64("f", 0, std::numeric_limits<int64_t>::max()).status().message(),
            "field 'f' is 9007199254740992, expected an integer");  // above 2^53: not exact
  // Numbers compare by value across representations; the exact integers differ from the
  // double they would round to.
  EXPECT_EQ(Json(3), Json(3.0));
  EXPECT_EQ(Json(uint64_t{7}), Json(7));
  EXPECT_FALSE(*j->Find("a") == Json(9007199254740992.0));
  EXPECT_FALSE(Json(-1) == Json(std::numeric_limits<uint64_t>::max()));
  auto back = Json::Parse(j->Dump());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, *j);
}

TEST(JsonTest, CheckedGettersNameTheField) {
  auto j = Json::Parse(R"({"n": 1, "s": "x", "a": [1], "b": true, "o": {}})");
  ASSERT_TRUE(j.ok());
  EXPECT_EQ(*j->GetNumber("n"), 1.0);
  EXPECT_EQ(*j->GetString("s"), "x");
  EXPECT_EQ((*j->GetArray("a"))->size(), 1u);
  EXPECT_EQ(*j->GetBool("b"), true);
  EXPECT_TRUE((*j->GetObject("o"))->empty());
  EXPECT_EQ(j->GetNumber("s").status().message(), "field 's' is a string, expected a number");
  EXPECT_EQ(j->GetString("a").status().message(), "field 'a' is an array, expected a string");
  EXPECT_EQ(j->GetArray("o").status().message(), "field 'o' is an object, expected an array");
  EXPECT_EQ(j->GetNumber("zz").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(j->GetNumber("zz").status().message(), "missing field 'zz'");
  EXPECT_EQ(Json(3).GetNumber("x").status().message(),
            "expected an object with field 'x', found a number");
  EXPECT_EQ(j->Find("nope"), nullptr);
  EXPECT_EQ(Json(1).Find("n"), nullptr);
}

TEST(JsonTest, ReadFileErrorsNameThePath) {
  const std::string dir = testing::MakeTempDir();
  auto missing = Json::ReadFile(dir + "/missing.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr(dir + "/missing.json"));
  const std::string bad = dir + "/bad.json";
  std::ofstream(bad) << "{\n  \"a\": [1,\n  2,,]\n}\n";
  auto r = Json::ReadFile(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr(bad + ": line 3, column 5: "));
  EXPECT_THAT(r.status().message(), HasSubstr("unexpected ','"));
}

}  // namespace
}  // namespace ngf::io
