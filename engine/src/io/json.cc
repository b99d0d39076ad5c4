#include "ngf/io/json.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string_view>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "file_util.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "nlohmann/json.hpp"

namespace ngf::io {
namespace {

using internal::Av;

constexpr int kMaxDepth = 512;

// Line and column (1-based, bytes) of byte offset `at`.
std::string LineColumn(std::string_view text, size_t at) {
  int line = 1;
  size_t line_start = 0;
  for (size_t i = 0; i < at && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return absl::StrCat("line ", line, ", column ", at - line_start + 1);
}

// Builds a Json from nlohmann's SAX events and checks what nlohmann does not: duplicate keys,
// depth and finite numbers. Each open container is a frame; a value goes into the top frame.
class Builder : public nlohmann::json_sax<nlohmann::json> {
 public:
  absl::StatusOr<Json> Finish(bool parsed) {
    if (!error_.ok()) return error_;
    if (!parsed) return InvalidArgument("malformed JSON");  // parse_error sets error_ first
    return std::move(root_);
  }

  bool null() override { return Put(Json()); }
  bool boolean(bool v) override { return Put(Json(v)); }
  bool number_integer(number_integer_t v) override { return Put(Json(static_cast<int64_t>(v))); }
  bool number_unsigned(number_unsigned_t v) override { return Put(Json(static_cast<uint64_t>(v))); }
  bool number_float(number_float_t v, const string_t& literal) override {
    if (!std::isfinite(v)) return Fail("number ", literal, " is out of range for a double");
    return Put(Json(static_cast<double>(v)));
  }
  bool string(string_t& v) override { return Put(Json(std::move(v))); }
  bool binary(binary_t&) override { return Fail("binary values are not JSON"); }

  bool start_object(std::size_t) override { return Open(Json(Json::Object{})); }
  bool key(string_t& k) override {
    Frame& f = stack_.back();
    if (f.value.as_object().count(k) != 0) {
      error_ = InvalidArgument("duplicate object key \"", k, "\" in the object at ",
                               Path(stack_.size() - 1));
      return false;
    }
    f.key = std::move(k);
    return true;
  }
  bool end_object() override { return Close(); }
  bool start_array(std::size_t) override { return Open(Json(Json::Array{})); }
  bool end_array() override { return Close(); }

  bool parse_error(std::size_t, const std::string&, const nlohmann::json::exception& e) override {
    // nlohmann's message is "[json.exception.parse_error.101] parse error at line 1, column 4:
    // syntax error while parsing value - ..." (the location is where its lexer stopped, just
    // past the offending token); the exception's tag is dropped.
    std::string_view what = e.what();
    if (const size_t p = what.find("] "); p != std::string_view::npos) what.remove_prefix(p + 2);
    constexpr std::string_view kAt = "parse error at ";
    if (what.substr(0, kAt.size()) == kAt) {
      what.remove_prefix(kAt.size());
      error_ = InvalidArgument(internal::Av(what));
    } else {  // out_of_range ("number overflow parsing '1e999'") has no location
      error_ = InvalidArgument("at ", Path(stack_.size()), ": ", internal::Av(what));
    }
    return false;
  }

 private:
  struct Frame {
    Json value;
    std::string key;  // the pending key of an object frame
  };

  // The place of the value being read inside the first `frames` open containers, as a JSON
  // pointer ("/objects/3/name"), for errors found after the syntax.
  std::string Path(size_t frames) const {
    std::string path;
    for (size_t i = 0; i < frames; ++i) {
      const Frame& f = stack_[i];
      if (f.value.is_object()) {
        absl::StrAppend(&path, "/", f.key);
      } else {
        absl::StrAppend(&path, "/", f.value.as_array().size());
      }
    }
    return path.empty() ? "/" : path;
  }

  template <typename... Args>
  bool Fail(const Args&... args) {
    error_ = InvalidArgument("at ", Path(stack_.size()), ": ", args...);
    return false;
  }

  bool Put(Json v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return true;
    }
    Frame& f = stack_.back();
    if (f.value.is_object()) {
      f.value.as_object().emplace(std::move(f.key), std::move(v));
    } else {
      f.value.as_array().push_back(std::move(v));
    }
    return true;
  }
  bool Open(Json container) {
    if (static_cast<int>(stack_.size()) >= kMaxDepth) {
      return Fail("nesting deeper than ", kMaxDepth, " levels");
    }
    stack_.push_back(Frame{std::move(container), {}});
    return true;
  }
  bool Close() {
    Json v = std::move(stack_.back().value);
    stack_.pop_back();
    return Put(std::move(v));
  }

  std::vector<Frame> stack_;
  Json root_;
  absl::Status error_;
};

void AppendDouble(double x, std::string* out) {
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

}  // namespace

// Reads the number alternatives the public accessors fold into a double.
class JsonAccess {
 public:
  static void AppendNumber(const Json& v, std::string* out) {
    if (const auto* i = std::get_if<int64_t>(&v.v_)) {
      absl::StrAppend(out, *i);
    } else if (const auto* u = std::get_if<uint64_t>(&v.v_)) {
      absl::StrAppend(out, *u);
    } else {
      AppendDouble(std::get<double>(v.v_), out);
    }
  }
  // The value of an integer or an integral double below 2^53, if it is one.
  static std::optional<long double> IntegralValue(const Json& v) {
    if (const auto* i = std::get_if<int64_t>(&v.v_)) return static_cast<long double>(*i);
    if (const auto* u = std::get_if<uint64_t>(&v.v_)) return static_cast<long double>(*u);
    return std::nullopt;
  }
  static bool NumbersEqual(const Json& a, const Json& b) {
    const auto* ia = std::get_if<int64_t>(&a.v_);
    const auto* ib = std::get_if<int64_t>(&b.v_);
    if (ia && ib) return *ia == *ib;
    const auto* ua = std::get_if<uint64_t>(&a.v_);
    const auto* ub = std::get_if<uint64_t>(&b.v_);
    if (ua && ub) return *ua == *ub;
    if ((ia || ua) && (ib || ub)) return false;  // int64 and uint64 values never overlap
    // One is a double: compare exactly in long double (64-bit mantissa holds any int64/uint64).
    return ToLongDouble(a) == ToLongDouble(b);
  }

 private:
  static long double ToLongDouble(const Json& v) {
    if (const auto i = IntegralValue(v)) return *i;
    return static_cast<long double>(std::get<double>(v.v_));
  }
};

namespace {

void DumpValue(const Json& v, int indent, int level, std::string* out) {
  if (v.is_null()) {
    out->append("null");
  } else if (v.is_bool()) {
    out->append(v.as_bool() ? "true" : "false");
  } else if (v.is_number()) {
    JsonAccess::AppendNumber(v, out);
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

Json::Json(uint64_t x) {
  if (x <= static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
    v_ = static_cast<int64_t>(x);
  } else {
    v_ = x;
  }
}

double Json::as_number() const {
  if (const auto* i = std::get_if<int64_t>(&v_)) return static_cast<double>(*i);
  if (const auto* u = std::get_if<uint64_t>(&v_)) return static_cast<double>(*u);
  return std::get<double>(v_);
}

bool operator==(const Json& a, const Json& b) {
  if (a.is_number() && b.is_number()) return JsonAccess::NumbersEqual(a, b);
  return a.v_ == b.v_;
}

const char* Json::type_name() const {
  static const char* const kNames[] = {"null",   "bool",   "number", "number",
                                       "number", "string", "array",  "object"};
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

absl::StatusOr<int64_t> Json::GetInt64(const std::string& key, int64_t min, int64_t max) const {
  NGF_ASSIGN_OR_RETURN(const Json* v, FindTyped(*this, key, "number", &Json::is_number));
  std::optional<long double> value = JsonAccess::IntegralValue(*v);
  if (!value) {
    const double d = v->as_number();
    if (d == std::floor(d) && std::abs(d) < 9007199254740992.0) value = d;
  }
  if (!value) {
    return InvalidArgument("field '", key, "' is ", v->Dump(), ", expected an integer");
  }
  if (*value < static_cast<long double>(min) || *value > static_cast<long double>(max)) {
    return InvalidArgument("field '", key, "' is ", v->Dump(), ", expected an integer in [", min,
                           ", ", max, "]");
  }
  return static_cast<int64_t>(*value);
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

absl::StatusOr<Json> Json::Parse(std::string_view text) {
  // nlohmann's lexer takes a NUL byte for the end of the input (what follows would be
  // ignored); a raw NUL is never valid JSON.
  if (const size_t nul = text.find('\0'); nul != std::string_view::npos) {
    return InvalidArgument(LineColumn(text, nul), ": byte 0x00 in JSON text");
  }
  Builder builder;
  const bool parsed = nlohmann::json::sax_parse(text.begin(), text.end(), &builder,
                                                nlohmann::json::input_format_t::json,
                                                /*strict=*/true, /*ignore_comments=*/false);
  return builder.Finish(parsed);
}

absl::StatusOr<Json> Json::ReadFile(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string text, io::ReadFile(path));
  absl::StatusOr<Json> json = Parse(text);
  if (!json.ok()) return Annotate(json.status(), path);
  return json;
}

}  // namespace ngf::io
