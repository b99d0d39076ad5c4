// A small JSON value with a strict parser and a writer. Used for objects.json,
// config files and the CLI's --json output.
//
// Parse reads RFC 8259 JSON through nlohmann-json's SAX parser (strict: no
// comments, trailing commas, NaN/Infinity, invalid UTF-8, lone surrogates or
// trailing garbage) and adds what nlohmann does not check: duplicate object
// keys are refused, numbers must be finite doubles, nesting is limited to 512
// levels. Integers are kept exact: a number written without a fraction or
// exponent that fits int64 or uint64 is stored as that integer. Syntax errors
// give "line L, column C: what" (1-based; columns count bytes); errors found
// after the syntax (duplicate keys, depth, range) name the value's path
// ("/objects/3/name").
//
// Dump prints integers exactly, integral doubles (|x| < 2^53) without a
// fraction ("3", not "3.0") and other doubles with the shortest of
// %.15g/%.16g/%.17g that reads back to the same double; non-finite numbers
// (not representable in JSON) are written as null. Strings are escaped per
// RFC 8259 (UTF-8 passed through).
//
// Numbers compare equal when they have the same value (Json(3) == Json(3.0)).
// Not thread-safe for concurrent mutation; const use from many threads is fine.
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
  Json(int x) : v_(static_cast<int64_t>(x)) {}
  Json(unsigned x) : v_(static_cast<int64_t>(x)) {}
  Json(int64_t x) : v_(x) {}
  Json(uint64_t x);  // stored as int64 when it fits
  Json(float x) : v_(static_cast<double>(x)) {}
  Json(double x) : v_(x) {}
  Json(const char* s) : v_(std::string(s)) {}
  Json(std::string s) : v_(std::move(s)) {}
  Json(std::string_view s) : v_(std::string(s)) {}
  Json(Array a) : v_(std::move(a)) {}
  Json(Object o) : v_(std::move(o)) {}

  bool is_null() const { return v_.index() == 0; }
  bool is_bool() const { return v_.index() == 1; }
  bool is_number() const { return v_.index() >= 2 && v_.index() <= 4; }
  // An exact integer (written without fraction or exponent, or built from one).
  bool is_integer() const { return v_.index() == 2 || v_.index() == 3; }
  bool is_string() const { return v_.index() == 5; }
  bool is_array() const { return v_.index() == 6; }
  bool is_object() const { return v_.index() == 7; }

  // Unchecked accessors (precondition: the matching is_*()). as_number
  // converts an integer to the nearest double.
  bool as_bool() const { return std::get<bool>(v_); }
  double as_number() const;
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
  // An integer field, exact, in [min, max]: an integral double below 2^53 is
  // taken too ("1e3"); a fraction or a value out of range is an error naming
  // the field and the value.
  absl::StatusOr<int64_t> GetInt64(const std::string& key, int64_t min, int64_t max) const;
  absl::StatusOr<std::string> GetString(const std::string& key) const;
  absl::StatusOr<const Array*> GetArray(const std::string& key) const;
  absl::StatusOr<bool> GetBool(const std::string& key) const;
  absl::StatusOr<const Object*> GetObject(const std::string& key) const;

  // "null", "bool", "number", "string", "array" or "object".
  const char* type_name() const;

  friend bool operator==(const Json& a, const Json& b);

  // Compact when indent < 0; otherwise pretty-printed with `indent` spaces.
  std::string Dump(int indent = -1) const;
  static absl::StatusOr<Json> Parse(std::string_view text);
  // Reads and parses a file; errors are prefixed with the path.
  static absl::StatusOr<Json> ReadFile(const std::string& path);

 private:
  friend class JsonAccess;
  std::variant<std::nullptr_t, bool, int64_t, uint64_t, double, std::string, Array, Object> v_;
};

}  // namespace ngf::io

#endif  // NGF_IO_JSON_H_
