// A small JSON value with a strict parser and a writer (RFC 8259 subset:
// no comments; numbers as double; strings UTF-8 with \uXXXX escapes decoded).
// Used for objects.json, config files and the CLI's --json output.
//
// Parse is strict: no trailing commas, comments, leading zeros, NaN/Infinity,
// unescaped control characters, lone surrogates, duplicate object keys or
// trailing garbage; nesting depth is limited to 512. Errors give
// "line L, column C: what" (1-based; columns count bytes).
//
// Dump prints integral numbers (|x| < 2^53) without a fraction ("3", not
// "3.0") and other numbers with the shortest of %.15g/%.16g/%.17g that reads
// back to the same double; non-finite numbers (not representable in JSON) are
// written as null. Strings are escaped per RFC 8259 (UTF-8 passed through).
#ifndef NGF_IO_JSON_H_
#define NGF_IO_JSON_H_

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "absl/status/statusor.h"

namespace ngf::io {

class Json {
 public:
  using Array = std::vector<Json>;
  using Object = std::map<std::string, Json>;  // keys sorted on output

  Json() = default;  // null
  Json(std::nullptr_t) {}
  Json(bool b) : v_(b) {}
  Json(int x) : v_(static_cast<double>(x)) {}
  Json(unsigned x) : v_(static_cast<double>(x)) {}
  Json(int64_t x) : v_(static_cast<double>(x)) {}
  Json(uint64_t x) : v_(static_cast<double>(x)) {}
  Json(float x) : v_(static_cast<double>(x)) {}
  Json(double x) : v_(x) {}
  Json(const char* s) : v_(std::string(s)) {}
  Json(std::string s) : v_(std::move(s)) {}
  Json(std::string_view s) : v_(std::string(s)) {}
  Json(Array a) : v_(std::move(a)) {}
  Json(Object o) : v_(std::move(o)) {}

  bool is_null() const { return v_.index() == 0; }
  bool is_bool() const { return v_.index() == 1; }
  bool is_number() const { return v_.index() == 2; }
  bool is_string() const { return v_.index() == 3; }
  bool is_array() const { return v_.index() == 4; }
  bool is_object() const { return v_.index() == 5; }

  // Unchecked accessors (precondition: the matching is_*()).
  bool as_bool() const { return std::get<bool>(v_); }
  double as_number() const { return std::get<double>(v_); }
  const std::string& as_string() const { return std::get<std::string>(v_); }
  const Array& as_array() const { return std::get<Array>(v_); }
  const Object& as_object() const { return std::get<Object>(v_); }
  Array& as_array() { return std::get<Array>(v_); }
  Object& as_object() { return std::get<Object>(v_); }

  // Object member access; operator[] on a null value turns it into an object
  // (precondition: the value is null or an object). Find returns nullptr when
  // the value is not an object or has no such key.
  Json& operator[](const std::string& key);
  const Json* Find(const std::string& key) const;

  // Checked field getters: the error names `key` and what was found instead
  // (NotFound when the field is missing, InvalidArgument for a wrong type).
  absl::StatusOr<double> GetNumber(const std::string& key) const;
  absl::StatusOr<std::string> GetString(const std::string& key) const;
  absl::StatusOr<const Array*> GetArray(const std::string& key) const;
  absl::StatusOr<bool> GetBool(const std::string& key) const;
  absl::StatusOr<const Object*> GetObject(const std::string& key) const;

  // "null", "bool", "number", "string", "array" or "object".
  const char* type_name() const;

  friend bool operator==(const Json& a, const Json& b) { return a.v_ == b.v_; }

  // Compact when indent < 0; otherwise pretty-printed with `indent` spaces.
  std::string Dump(int indent = -1) const;
  static absl::StatusOr<Json> Parse(std::string_view text);
  // Reads and parses a file; errors are prefixed with the path.
  static absl::StatusOr<Json> ReadFile(const std::string& path);

 private:
  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> v_;
};

}  // namespace ngf::io

#endif  // NGF_IO_JSON_H_
