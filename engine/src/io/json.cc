#include "ngf/io/json.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string_view>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "file_util.h"
#include "ngf/core/status.h"

namespace ngf::io {
namespace {

using internal::AppendUtf8;
using internal::Av;

constexpr int kMaxDepth = 512;

// Describes the byte at `s[pos]` for an error message.
std::string DescribeChar(std::string_view s, size_t pos) {
  if (pos >= s.size()) return "end of input";
  const unsigned char c = static_cast<unsigned char>(s[pos]);
  if (c >= 0x21 && c < 0x7f) return absl::StrCat("'", std::string(1, static_cast<char>(c)), "'");
  static const char kHex[] = "0123456789abcdef";
  std::string hex = "0x";
  hex += kHex[c >> 4];
  hex += kHex[c & 15];
  return absl::StrCat("byte ", hex);
}

class Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) {}

  absl::StatusOr<Json> ParseDocument() {
    SkipWhitespace();
    Json value;
    NGF_RETURN_IF_ERROR(ParseValue(&value, 0));
    SkipWhitespace();
    if (pos_ != s_.size()) {
      return Error(pos_, "unexpected ", DescribeChar(s_, pos_), " after the JSON value");
    }
    return value;
  }

 private:
  template <typename... Args>
  absl::Status Error(size_t at, const Args&... args) const {
    int line = 1;
    size_t line_start = 0;
    for (size_t i = 0; i < at && i < s_.size(); ++i) {
      if (s_[i] == '\n') {
        ++line;
        line_start = i + 1;
      }
    }
    return InvalidArgument("line ", line, ", column ", at - line_start + 1, ": ", args...);
  }

  void SkipWhitespace() {
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
      ++pos_;
    }
  }

  bool Consume(char c) {
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  absl::Status ParseValue(Json* out, int depth) {
    if (pos_ >= s_.size()) return Error(pos_, "unexpected end of input, expected a value");
    const char c = s_[pos_];
    switch (c) {
      case '{':
        return ParseObject(out, depth + 1);
      case '[':
        return ParseArray(out, depth + 1);
      case '"': {
        std::string str;
        NGF_RETURN_IF_ERROR(ParseString(&str));
        *out = Json(std::move(str));
        return absl::OkStatus();
      }
      case 't':
        return ParseLiteral("true", Json(true), out);
      case 'f':
        return ParseLiteral("false", Json(false), out);
      case 'n':
        return ParseLiteral("null", Json(), out);
      default:
        if (c == '-' || (c >= '0' && c <= '9')) return ParseNumber(out);
        return Error(pos_, "unexpected ", DescribeChar(s_, pos_), ", expected a value");
    }
  }

  absl::Status ParseLiteral(std::string_view word, Json value, Json* out) {
    if (s_.substr(pos_, word.size()) != word) {
      return Error(pos_, "invalid literal, expected '", Av(word), "'");
    }
    pos_ += word.size();
    *out = std::move(value);
    return absl::OkStatus();
  }

  absl::Status ParseObject(Json* out, int depth) {
    if (depth > kMaxDepth) return Error(pos_, "nesting deeper than ", kMaxDepth, " levels");
    ++pos_;  // '{'
    Json::Object object;
    SkipWhitespace();
    if (Consume('}')) {
      *out = Json(std::move(object));
      return absl::OkStatus();
    }
    while (true) {
      SkipWhitespace();
      if (pos_ >= s_.size() || s_[pos_] != '"') {
        return Error(pos_, "expected a string key in object, found ", DescribeChar(s_, pos_));
      }
      const size_t key_pos = pos_;
      std::string key;
      NGF_RETURN_IF_ERROR(ParseString(&key));
      SkipWhitespace();
      if (!Consume(':')) {
        return Error(pos_, "expected ':' after object key, found ", DescribeChar(s_, pos_));
      }
      SkipWhitespace();
      Json value;
      NGF_RETURN_IF_ERROR(ParseValue(&value, depth));
      if (!object.emplace(key, std::move(value)).second) {
        return Error(key_pos, "duplicate object key \"", key, "\"");
      }
      SkipWhitespace();
      if (Consume('}')) break;
      if (!Consume(',')) {
        return Error(pos_, "expected ',' or '}' in object, found ", DescribeChar(s_, pos_));
      }
    }
    *out = Json(std::move(object));
    return absl::OkStatus();
  }

  absl::Status ParseArray(Json* out, int depth) {
    if (depth > kMaxDepth) return Error(pos_, "nesting deeper than ", kMaxDepth, " levels");
    ++pos_;  // '['
    Json::Array array;
    SkipWhitespace();
    if (Consume(']')) {
      *out = Json(std::move(array));
      return absl::OkStatus();
    }
    while (true) {
      SkipWhitespace();
      Json value;
      NGF_RETURN_IF_ERROR(ParseValue(&value, depth));
      array.push_back(std::move(value));
      SkipWhitespace();
      if (Consume(']')) break;
      if (!Consume(',')) {
        return Error(pos_, "expected ',' or ']' in array, found ", DescribeChar(s_, pos_));
      }
    }
    *out = Json(std::move(array));
    return absl::OkStatus();
  }

  bool ParseHex4(size_t at, uint32_t* v) const {
    if (at + 4 > s_.size()) return false;
    *v = 0;
    for (size_t i = at; i < at + 4; ++i) {
      const char c = s_[i];
      uint32_t d;
      if (c >= '0' && c <= '9') {
        d = static_cast<uint32_t>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        d = static_cast<uint32_t>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        d = static_cast<uint32_t>(c - 'A' + 10);
      } else {
        return false;
      }
      *v = *v * 16 + d;
    }
    return true;
  }

  // Validates one UTF-8 sequence starting at pos_ (a byte >= 0x80) and copies it.
  absl::Status CopyUtf8(std::string* out) {
    const auto byte = [&](size_t i) { return static_cast<unsigned char>(s_[i]); };
    const unsigned char c = byte(pos_);
    size_t len;
    uint32_t cp;
    if (c >= 0xc2 && c <= 0xdf) {
      len = 2, cp = c & 0x1f;
    } else if (c >= 0xe0 && c <= 0xef) {
      len = 3, cp = c & 0x0f;
    } else if (c >= 0xf0 && c <= 0xf4) {
      len = 4, cp = c & 0x07;
    } else {
      return Error(pos_, "invalid UTF-8 ", DescribeChar(s_, pos_), " in string");
    }
    if (pos_ + len > s_.size()) return Error(pos_, "truncated UTF-8 sequence in string");
    for (size_t i = 1; i < len; ++i) {
      const unsigned char cc = byte(pos_ + i);
      if ((cc & 0xc0) != 0x80) return Error(pos_ + i, "invalid UTF-8 continuation in string");
      cp = (cp << 6) | (cc & 0x3f);
    }
    if ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10ffff)) ||
        (cp >= 0xd800 && cp <= 0xdfff)) {
      return Error(pos_, "invalid UTF-8 sequence in string");
    }
    out->append(s_.data() + pos_, len);
    pos_ += len;
    return absl::OkStatus();
  }

  absl::Status ParseString(std::string* out) {
    const size_t start = pos_;
    ++pos_;  // opening quote
    while (true) {
      if (pos_ >= s_.size()) return Error(start, "unterminated string");
      const unsigned char c = static_cast<unsigned char>(s_[pos_]);
      if (c == '"') {
        ++pos_;
        return absl::OkStatus();
      }
      if (c < 0x20)
        return Error(pos_, "unescaped control character ", DescribeChar(s_, pos_), " in string");
      if (c >= 0x80) {
        NGF_RETURN_IF_ERROR(CopyUtf8(out));
        continue;
      }
      if (c != '\\') {
        out->push_back(static_cast<char>(c));
        ++pos_;
        continue;
      }
      const size_t esc = pos_;
      if (pos_ + 1 >= s_.size()) return Error(start, "unterminated string");
      const char e = s_[pos_ + 1];
      pos_ += 2;
      switch (e) {
        case '"':
          out->push_back('"');
          break;
        case '\\':
          out->push_back('\\');
          break;
        case '/':
          out->push_back('/');
          break;
        case 'b':
          out->push_back('\b');
          break;
        case 'f':
          out->push_back('\f');
          break;
        case 'n':
          out->push_back('\n');
          break;
        case 'r':
          out->push_back('\r');
          break;
        case 't':
          out->push_back('\t');
          break;
        case 'u': {
          uint32_t cp;
          if (!ParseHex4(pos_, &cp)) return Error(esc, "invalid \\u escape (needs 4 hex digits)");
          pos_ += 4;
          if (cp >= 0xdc00 && cp <= 0xdfff) {
            return Error(esc, "lone low surrogate in \\u escape");
          }
          if (cp >= 0xd800 && cp <= 0xdbff) {
            uint32_t lo;
            if (pos_ + 1 >= s_.size() || s_[pos_] != '\\' || s_[pos_ + 1] != 'u' ||
                !ParseHex4(pos_ + 2, &lo) || lo < 0xdc00 || lo > 0xdfff) {
              return Error(esc, "high surrogate in \\u escape not followed by a low surrogate");
            }
            pos_ += 6;
            cp = 0x10000 + ((cp - 0xd800) << 10) + (lo - 0xdc00);
          }
          AppendUtf8(cp, out);
          break;
        }
        default:
          return Error(esc, "invalid escape '\\", std::string(1, e), "' in string");
      }
    }
  }

  absl::Status ParseNumber(Json* out) {
    const size_t start = pos_;
    const auto digit = [&](size_t i) { return i < s_.size() && s_[i] >= '0' && s_[i] <= '9'; };
    size_t i = pos_;
    if (s_[i] == '-') ++i;
    if (!digit(i)) return Error(i, "expected a digit in number, found ", DescribeChar(s_, i));
    if (s_[i] == '0') {
      ++i;
      if (digit(i)) return Error(start, "leading zeros are not allowed in numbers");
    } else {
      while (digit(i)) ++i;
    }
    if (i < s_.size() && s_[i] == '.') {
      ++i;
      if (!digit(i)) return Error(i, "expected a digit after '.', found ", DescribeChar(s_, i));
      while (digit(i)) ++i;
    }
    if (i < s_.size() && (s_[i] == 'e' || s_[i] == 'E')) {
      ++i;
      if (i < s_.size() && (s_[i] == '+' || s_[i] == '-')) ++i;
      if (!digit(i)) {
        return Error(i, "expected a digit in exponent, found ", DescribeChar(s_, i));
      }
      while (digit(i)) ++i;
    }
    double v = 0;
    const char* b = s_.data() + start;
    const char* e = s_.data() + i;
    const auto [ptr, ec] = std::from_chars(b, e, v);
    if (ec == std::errc::result_out_of_range) {
      // Overflow is an error; underflow goes to the nearest representable value.
      v = std::strtod(std::string(b, e).c_str(), nullptr);
      if (std::isinf(v)) {
        return Error(start, "number ", std::string(b, e), " is out of range for a double");
      }
    } else if (ec != std::errc() || ptr != e) {
      return Error(start, "invalid number");
    }
    pos_ = i;
    *out = Json(v);
    return absl::OkStatus();
  }

  std::string_view s_;
  size_t pos_ = 0;
};

void AppendNumber(double x, std::string* out) {
  if (!std::isfinite(x)) {
    out->append("null");
    return;
  }
  if (x == std::floor(x) && std::abs(x) < 9007199254740992.0) {
    absl::StrAppend(out, static_cast<int64_t>(x));
    return;
  }
  char buf[40];
  char* end = buf;
  for (int precision : {15, 16, 17}) {
    end = std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::general, precision).ptr;
    double back = 0;
    std::from_chars(buf, end, back);
    if (back == x) break;
  }
  out->append(buf, end);
}

void AppendString(const std::string& s, std::string* out) {
  static const char kHex[] = "0123456789abcdef";
  out->push_back('"');
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out->append("\\\"");
        break;
      case '\\':
        out->append("\\\\");
        break;
      case '\b':
        out->append("\\b");
        break;
      case '\f':
        out->append("\\f");
        break;
      case '\n':
        out->append("\\n");
        break;
      case '\r':
        out->append("\\r");
        break;
      case '\t':
        out->append("\\t");
        break;
      default:
        if (c < 0x20) {
          out->append("\\u00");
          out->push_back(kHex[c >> 4]);
          out->push_back(kHex[c & 15]);
        } else {
          out->push_back(ch);
        }
    }
  }
  out->push_back('"');
}

void Newline(int indent, int level, std::string* out) {
  out->push_back('\n');
  out->append(static_cast<size_t>(indent) * level, ' ');
}

void DumpValue(const Json& v, int indent, int level, std::string* out) {
  if (v.is_null()) {
    out->append("null");
  } else if (v.is_bool()) {
    out->append(v.as_bool() ? "true" : "false");
  } else if (v.is_number()) {
    AppendNumber(v.as_number(), out);
  } else if (v.is_string()) {
    AppendString(v.as_string(), out);
  } else if (v.is_array()) {
    const Json::Array& a = v.as_array();
    out->push_back('[');
    for (size_t i = 0; i < a.size(); ++i) {
      if (i > 0) out->push_back(',');
      if (indent >= 0) Newline(indent, level + 1, out);
      DumpValue(a[i], indent, level + 1, out);
    }
    if (indent >= 0 && !a.empty()) Newline(indent, level, out);
    out->push_back(']');
  } else {
    const Json::Object& o = v.as_object();
    out->push_back('{');
    bool first = true;
    for (const auto& [key, value] : o) {
      if (!first) out->push_back(',');
      first = false;
      if (indent >= 0) Newline(indent, level + 1, out);
      AppendString(key, out);
      out->append(indent >= 0 ? ": " : ":");
      DumpValue(value, indent, level + 1, out);
    }
    if (indent >= 0 && !o.empty()) Newline(indent, level, out);
    out->push_back('}');
  }
}

const char* Article(const char* type) { return type[0] == 'a' || type[0] == 'o' ? "an" : "a"; }

}  // namespace

const char* Json::type_name() const {
  static const char* const kNames[] = {"null", "bool", "number", "string", "array", "object"};
  return kNames[v_.index()];
}

Json& Json::operator[](const std::string& key) {
  if (is_null()) v_ = Object();
  return std::get<Object>(v_)[key];
}

const Json* Json::Find(const std::string& key) const {
  if (!is_object()) return nullptr;
  const Object& o = std::get<Object>(v_);
  const auto it = o.find(key);
  return it == o.end() ? nullptr : &it->second;
}

namespace {

// Looks up `key` in `json` and checks that it has type `expected`.
absl::StatusOr<const Json*> FindTyped(const Json& json, const std::string& key,
                                      const char* expected, bool (Json::*is_type)() const) {
  if (!json.is_object()) {
    return InvalidArgument("expected an object with field '", key, "', found ",
                           Article(json.type_name()), " ", json.type_name());
  }
  const Json* v = json.Find(key);
  if (v == nullptr) return NotFound("missing field '", key, "'");
  if (!(v->*is_type)()) {
    return InvalidArgument("field '", key, "' is ", Article(v->type_name()), " ", v->type_name(),
                           ", expected ", Article(expected), " ", expected);
  }
  return v;
}

}  // namespace

absl::StatusOr<double> Json::GetNumber(const std::string& key) const {
  NGF_ASSIGN_OR_RETURN(const Json* v, FindTyped(*this, key, "number", &Json::is_number));
  return v->as_number();
}

absl::StatusOr<std::string> Json::GetString(const std::string& key) const {
  NGF_ASSIGN_OR_RETURN(const Json* v, FindTyped(*this, key, "string", &Json::is_string));
  return v->as_string();
}

absl::StatusOr<const Json::Array*> Json::GetArray(const std::string& key) const {
  NGF_ASSIGN_OR_RETURN(const Json* v, FindTyped(*this, key, "array", &Json::is_array));
  return &v->as_array();
}

absl::StatusOr<bool> Json::GetBool(const std::string& key) const {
  NGF_ASSIGN_OR_RETURN(const Json* v, FindTyped(*this, key, "bool", &Json::is_bool));
  return v->as_bool();
}

absl::StatusOr<const Json::Object*> Json::GetObject(const std::string& key) const {
  NGF_ASSIGN_OR_RETURN(const Json* v, FindTyped(*this, key, "object", &Json::is_object));
  return &v->as_object();
}

std::string Json::Dump(int indent) const {
  std::string out;
  DumpValue(*this, indent, 0, &out);
  return out;
}

absl::StatusOr<Json> Json::Parse(std::string_view text) { return Parser(text).ParseDocument(); }

absl::StatusOr<Json> Json::ReadFile(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string text, internal::ReadFileToString(path));
  absl::StatusOr<Json> json = Parse(text);
  if (!json.ok()) return Annotate(json.status(), path);
  return json;
}

}  // namespace ngf::io
