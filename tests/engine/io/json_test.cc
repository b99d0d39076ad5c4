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

TEST(JsonTest, ErrorsGiveLineAndColumn) {
  EXPECT_EQ(ErrorOf("{\"a\": 1,\n  \"b\": }"),
            "line 2, column 8: unexpected '}', expected a value");
  EXPECT_EQ(ErrorOf("[1, 2,]"), "line 1, column 7: unexpected ']', expected a value");
  EXPECT_EQ(ErrorOf("{\"a\": 1,}"), "line 1, column 9: expected a string key in object, found '}'");
  EXPECT_EQ(ErrorOf("[1 2]"), "line 1, column 4: expected ',' or ']' in array, found '2'");
  EXPECT_EQ(ErrorOf("{\"a\" 1}"), "line 1, column 6: expected ':' after object key, found '1'");
  EXPECT_EQ(ErrorOf("\n\n  012"), "line 3, column 3: leading zeros are not allowed in numbers");
  EXPECT_EQ(ErrorOf("1 2"), "line 1, column 3: unexpected '2' after the JSON value");
  EXPECT_EQ(ErrorOf("{\"k\":1,\n\"k\":2}"), "line 2, column 1: duplicate object key \"k\"");
  EXPECT_EQ(ErrorOf("\"abc"), "line 1, column 1: unterminated string");
  EXPECT_EQ(ErrorOf("\"a\nb\""),
            "line 1, column 3: unescaped control character byte 0x0a in string");
  EXPECT_EQ(ErrorOf("\"\\x\""), "line 1, column 2: invalid escape '\\x' in string");
  EXPECT_EQ(ErrorOf("\"\\ud800\""),
            "line 1, column 2: high surrogate in \\u escape not followed by a low surrogate");
  EXPECT_EQ(ErrorOf("\"\\udc00\""), "line 1, column 2: lone low surrogate in \\u escape");
  EXPECT_EQ(ErrorOf("\"\xff\""), "line 1, column 2: invalid UTF-8 byte 0xff in string");
  EXPECT_EQ(ErrorOf("tru"), "line 1, column 1: invalid literal, expected 'true'");
  EXPECT_EQ(ErrorOf("NaN"), "line 1, column 1: unexpected 'N', expected a value");
  EXPECT_EQ(ErrorOf("-"), "line 1, column 2: expected a digit in number, found end of input");
  EXPECT_EQ(ErrorOf("1."), "line 1, column 3: expected a digit after '.', found end of input");
  EXPECT_EQ(ErrorOf("1e+"), "line 1, column 4: expected a digit in exponent, found end of input");
  EXPECT_EQ(ErrorOf("1e999"), "line 1, column 1: number 1e999 is out of range for a double");
  EXPECT_EQ(ErrorOf(""), "line 1, column 1: unexpected end of input, expected a value");
  EXPECT_EQ(ErrorOf("// c\n1"), "line 1, column 1: unexpected '/', expected a value");
  EXPECT_THAT(ErrorOf(std::string(1000, '[')), HasSubstr("nesting deeper than 512 levels"));
  EXPECT_EQ(ErrorOf(std::string(100, '[') + std::string(100, ']')), "OK");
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
  EXPECT_EQ(r.status().message(), bad + ": line 3, column 5: unexpected ',', expected a value");
}

}  // namespace
}  // namespace ngf::io
