#include "ngf/io/npy.h"

#include <bit>
#include <cstring>
#include <limits>
#include <string_view>

#include "absl/strings/str_cat.h"
#include "file_util.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"

namespace ngf::io {
namespace {

static_assert(std::endian::native == std::endian::little, "npy IO assumes a little-endian host");

using internal::Av;

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicLen = 6;
constexpr size_t kMaxDims = 64;  // numpy's NPY_MAXDIMS
constexpr size_t kAlign = 64;

size_t ItemSize(NpyDtype d) {
  switch (d) {
    case NpyDtype::kFloat32:
    case NpyDtype::kInt32:
      return 4;
    case NpyDtype::kFloat64:
    case NpyDtype::kInt64:
      return 8;
    case NpyDtype::kUint8:
    case NpyDtype::kBool:
      return 1;
  }
  return 0;
}

const char* Descr(NpyDtype d) {
  switch (d) {
    case NpyDtype::kFloat32:
      return "<f4";
    case NpyDtype::kFloat64:
      return "<f8";
    case NpyDtype::kInt32:
      return "<i4";
    case NpyDtype::kInt64:
      return "<i8";
    case NpyDtype::kUint8:
      return "|u1";
    case NpyDtype::kBool:
      return "|b1";
  }
  return "?";
}

std::string ShapeStr(const std::vector<size_t>& shape) {
  return internal::ShapeString(shape.data(), shape.size());
}

std::string ExpectedShapeStr(const std::vector<int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ",";
    if (shape[i] < 0) {
      s += "*";
    } else {
      absl::StrAppend(&s, shape[i]);
    }
  }
  if (shape.size() == 1) s += ",";
  s += ")";
  return s;
}

// Product of the extents, or false on overflow.
bool ElementCount(const std::vector<size_t>& shape, size_t* n) {
  size_t count = 1;
  for (size_t d : shape) {
    if (d != 0 && count > std::numeric_limits<size_t>::max() / d) return false;
    count *= d;
  }
  *n = count;
  return true;
}

// ---------------------------------------------------------------------------
// The header is a Python dict literal, e.g.
//   {'descr': '<f8', 'fortran_order': False, 'shape': (256, 4, 4), }
// Values are strings, True/False or tuples of non-negative integers.

class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& path) : s_(text), path_(path) {}

  absl::Status Parse(std::string* descr, bool* fortran, std::vector<size_t>* shape) {
    bool have_descr = false, have_fortran = false, have_shape = false;
    SkipSpace();
    if (!Consume('{')) return Error("header is not a dict (expected '{')");
    while (true) {
      SkipSpace();
      if (Consume('}')) break;
      std::string key;
      NGF_RETURN_IF_ERROR(ParseString(&key, "a quoted key"));
      SkipSpace();
      if (!Consume(':')) return Error("expected ':' after key '", key, "'");
      SkipSpace();
      if (key == "descr") {
        if (pos_ < s_.size() && s_[pos_] == '[') {
          return InvalidArgument(path_,
                                 ": header field 'descr' is a structured dtype "
                                 "(unsupported; supported: <f4, <f8, <i4, <i8, |u1, |b1)");
        }
        NGF_RETURN_IF_ERROR(ParseString(descr, "a quoted dtype for 'descr'"));
        have_descr = true;
      } else if (key == "fortran_order") {
        if (Match("True")) {
          *fortran = true;
        } else if (Match("False")) {
          *fortran = false;
        } else {
          return Error("header field 'fortran_order' must be True or False");
        }
        have_fortran = true;
      } else if (key == "shape") {
        NGF_RETURN_IF_ERROR(ParseShape(shape));
        have_shape = true;
      } else {
        NGF_RETURN_IF_ERROR(SkipValue(key));
      }
      SkipSpace();
      if (Consume('}')) break;
      if (!Consume(',')) return Error("expected ',' or '}' after header field '", key, "'");
    }
    if (!have_descr) return InvalidArgument(path_, ": header has no 'descr' field");
    if (!have_fortran) return InvalidArgument(path_, ": header has no 'fortran_order' field");
    if (!have_shape) return InvalidArgument(path_, ": header has no 'shape' field");
    return absl::OkStatus();
  }

 private:
  template <typename... Args>
  absl::Status Error(const Args&... args) const {
    return InvalidArgument(path_, ": bad npy header at byte ", pos_, ": ", args...);
  }
  void SkipSpace() {
    while (pos_ < s_.size() &&
           (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) {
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
  bool Match(std::string_view word) {
    if (s_.substr(pos_, word.size()) == word) {
      pos_ += word.size();
      return true;
    }
    return false;
  }
  absl::Status ParseString(std::string* out, const char* what) {
    if (pos_ >= s_.size() || (s_[pos_] != '\'' && s_[pos_] != '"')) {
      return Error("expected ", what);
    }
    const char quote = s_[pos_++];
    const size_t end = s_.find(quote, pos_);
    if (end == std::string_view::npos) return Error("unterminated string");
    *out = std::string(s_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return absl::OkStatus();
  }
  absl::Status ParseShape(std::vector<size_t>* shape) {
    shape->clear();
    if (!Consume('(')) return Error("header field 'shape' must be a tuple");
    while (true) {
      SkipSpace();
      if (Consume(')')) break;
      const size_t start = pos_;
      uint64_t v = 0;
      while (pos_ < s_.size() && s_[pos_] >= '0' && s_[pos_] <= '9') {
        const uint64_t digit = static_cast<uint64_t>(s_[pos_] - '0');
        if (v > (std::numeric_limits<uint64_t>::max() - digit) / 10) {
          return Error("header field 'shape' has an extent that is too large");
        }
        v = v * 10 + digit;
        ++pos_;
      }
      if (pos_ == start) return Error("header field 'shape' must hold non-negative integers");
      if (pos_ < s_.size() && s_[pos_] == 'L') ++pos_;  // Python 2 long suffix
      if (shape->size() == kMaxDims) {
        return Error("header field 'shape' has more than ", kMaxDims, " extents");
      }
      shape->push_back(static_cast<size_t>(v));
      SkipSpace();
      if (Consume(')')) break;
      if (!Consume(',')) return Error("expected ',' or ')' in header field 'shape'");
    }
    return absl::OkStatus();
  }
  // Skips an unknown value: a string, a word, or a bracketed group.
  absl::Status SkipValue(const std::string& key) {
    int depth = 0;
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c == '\'' || c == '"') {
        std::string ignored;
        NGF_RETURN_IF_ERROR(ParseString(&ignored, "a string"));
        continue;
      }
      if (c == '(' || c == '[' || c == '{') ++depth;
      if (c == ')' || c == ']' || c == '}') {
        if (depth == 0) return absl::OkStatus();
        --depth;
      }
      if (c == ',' && depth == 0) return absl::OkStatus();
      ++pos_;
    }
    return Error("unterminated value for header field '", key, "'");
  }

  std::string_view s_;
  const std::string& path_;
  size_t pos_ = 0;
};

absl::StatusOr<NpyDtype> DtypeFromDescr(const std::string& descr, const std::string& path) {
  static constexpr const char* kSupported = "supported: <f4, <f8, <i4, <i8, |u1, |b1";
  if (descr.size() >= 2) {
    const char order = descr[0];
    const std::string kind = descr.substr(1);
    if (kind == "u1" || kind == "b1") {
      if (order == '|' || order == '<' || order == '>' || order == '=') {
        return kind == "u1" ? NpyDtype::kUint8 : NpyDtype::kBool;
      }
    } else if (kind == "f4" || kind == "f8" || kind == "i4" || kind == "i8") {
      if (order == '>') {
        return absl::UnimplementedError(
            absl::StrCat(path, ": header field 'descr' is '", descr,
                         "', a big-endian dtype (unsupported; save with '<", kind, "')"));
      }
      if (order == '<') {
        if (kind == "f4") return NpyDtype::kFloat32;
        if (kind == "f8") return NpyDtype::kFloat64;
        if (kind == "i4") return NpyDtype::kInt32;
        return NpyDtype::kInt64;
      }
    }
  }
  return absl::UnimplementedError(absl::StrCat(path, ": header field 'descr' is '", descr,
                                               "', an unsupported dtype (", kSupported, ")"));
}

template <typename T>
T Load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

absl::Status WriteRaw(const std::string& path, NpyDtype dtype, const void* data, size_t n,
                      const std::vector<size_t>& shape) {
  size_t count;
  if (!ElementCount(shape, &count) || count != n) {
    return InvalidArgument(path, ": npy data has ", n, " elements but shape ", ShapeStr(shape),
                           " needs ", ElementCount(shape, &count) ? std::to_string(count) : "more");
  }
  // Header text exactly as numpy's _write_array_header writes it (version 1.0).
  std::string shape_repr = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) shape_repr += ", ";
    absl::StrAppend(&shape_repr, shape[i]);
  }
  if (shape.size() == 1) shape_repr += ",";
  shape_repr += ")";
  std::string header = absl::StrCat("{'descr': '", Descr(dtype),
                                    "', 'fortran_order': False, 'shape': ", shape_repr, ", }");
  // Spare room so the first axis can grow in place (numpy >= 1.24 does this).
  if (!shape.empty()) {
    const size_t digits = std::to_string(shape[0]).size();
    header.append(digits < 21 ? 21 - digits : 0, ' ');
  }
  const size_t hlen = header.size() + 1;  // + '\n'
  const size_t padlen = kAlign - ((kMagicLen + 2 + 2 + hlen) % kAlign);
  const size_t total_header = hlen + padlen;
  if (total_header > std::numeric_limits<uint16_t>::max()) {
    return InvalidArgument(path, ": npy header too long for format 1.0");
  }
  std::string out;
  const size_t nbytes = n * ItemSize(dtype);
  out.reserve(kMagicLen + 4 + total_header + nbytes);
  out.append(kMagic, kMagicLen);
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(total_header & 0xff));
  out.push_back(static_cast<char>(total_header >> 8));
  out += header;
  out.append(padlen, ' ');
  out.push_back('\n');
  if (nbytes > 0) out.append(static_cast<const char*>(data), nbytes);
  return WriteFileAtomic(path, out);
}

}  // namespace

const char* NpyDtypeName(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32:
      return "float32";
    case NpyDtype::kFloat64:
      return "float64";
    case NpyDtype::kInt32:
      return "int32";
    case NpyDtype::kInt64:
      return "int64";
    case NpyDtype::kUint8:
      return "uint8";
    case NpyDtype::kBool:
      return "bool";
  }
  return "unknown";
}

size_t NpyArray::num_elements() const {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

std::vector<double> NpyArray::ToDouble() const {
  const size_t n = std::min(num_elements(), bytes.size() / ItemSize(dtype));
  std::vector<double> out(n);
  const uint8_t* p = bytes.data();
  for (size_t i = 0; i < n; ++i) {
    switch (dtype) {
      case NpyDtype::kFloat32:
        out[i] = Load<float>(p + 4 * i);
        break;
      case NpyDtype::kFloat64:
        out[i] = Load<double>(p + 8 * i);
        break;
      case NpyDtype::kInt32:
        out[i] = Load<int32_t>(p + 4 * i);
        break;
      case NpyDtype::kInt64:
        out[i] = static_cast<double>(Load<int64_t>(p + 8 * i));
        break;
      case NpyDtype::kUint8:
        out[i] = p[i];
        break;
      case NpyDtype::kBool:
        out[i] = p[i] != 0 ? 1.0 : 0.0;
        break;
    }
  }
  return out;
}

absl::Status NpyArray::ExpectShape(const std::vector<int64_t>& expected_shape,
                                   const std::string& what) const {
  return ExpectNpyShape(shape, expected_shape, what);
}

absl::Status ExpectNpyShape(const std::vector<size_t>& shape,
                            const std::vector<int64_t>& expected_shape, const std::string& what) {
  bool match = expected_shape.size() == shape.size();
  for (size_t i = 0; match && i < shape.size(); ++i) {
    if (expected_shape[i] >= 0 && static_cast<size_t>(expected_shape[i]) != shape[i]) {
      match = false;
    }
  }
  if (!match) {
    return InvalidArgument(what, ": expected shape ", ExpectedShapeStr(expected_shape), ", found ",
                           ShapeStr(shape));
  }
  return absl::OkStatus();
}

absl::Status NpyArray::Expect(NpyDtype expected_dtype, const std::vector<int64_t>& expected_shape,
                              const std::string& what) const {
  if (dtype != expected_dtype) {
    return InvalidArgument(what, ": expected dtype ", NpyDtypeName(expected_dtype), ", found ",
                           NpyDtypeName(dtype));
  }
  return ExpectShape(expected_shape, what);
}

absl::StatusOr<NpyArray> ReadNpy(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string data, ReadFile(path));
  return ParseNpy(data, path);
}

absl::StatusOr<NpyArray> ParseNpy(std::string_view data, const std::string& path) {
  NGF_ASSIGN_OR_RETURN(NpyHeader header, ParseNpyHeader(data, path));
  NpyArray array;
  array.dtype = header.dtype;
  array.shape = std::move(header.shape);
  const std::string_view bytes = data.substr(header.data_offset, header.data_bytes);
  array.bytes.assign(bytes.begin(), bytes.end());
  return array;
}

absl::StatusOr<NpyHeader> ParseNpyHeader(std::string_view data, const std::string& path) {
  if (data.size() < kMagicLen + 2 || std::memcmp(data.data(), kMagic, kMagicLen) != 0) {
    return InvalidArgument(path, ": not an npy file (bad magic; expected \\x93NUMPY)");
  }
  const int major = static_cast<uint8_t>(data[6]);
  const int minor = static_cast<uint8_t>(data[7]);
  size_t header_len;
  size_t header_start;
  if (major == 1 && minor == 0) {
    if (data.size() < 10) return DataLoss(path, ": truncated npy header");
    header_len =
        static_cast<uint8_t>(data[8]) | (static_cast<size_t>(static_cast<uint8_t>(data[9])) << 8);
    header_start = 10;
  } else if ((major == 2 || major == 3) && minor == 0) {
    if (data.size() < 12) return DataLoss(path, ": truncated npy header");
    header_len = 0;
    for (int i = 3; i >= 0; --i) header_len = (header_len << 8) | static_cast<uint8_t>(data[8 + i]);
    header_start = 12;
  } else {
    return absl::UnimplementedError(absl::StrCat(path, ": unsupported npy format version ", major,
                                                 ".", minor, " (1.0, 2.0 and 3.0 are supported)"));
  }
  if (data.size() - header_start < header_len) {
    return DataLoss(path, ": truncated npy header: expected ", header_len, " bytes, found ",
                    data.size() - header_start);
  }
  const std::string_view header(data.data() + header_start, header_len);
  std::string descr;
  bool fortran = false;
  NpyHeader array;
  NGF_RETURN_IF_ERROR(HeaderParser(header, path).Parse(&descr, &fortran, &array.shape));
  NGF_ASSIGN_OR_RETURN(array.dtype, DtypeFromDescr(descr, path));
  if (fortran) {
    // Arrays with at most one extent > 1 have the same layout in both orders.
    int non_unit = 0;
    for (size_t d : array.shape) non_unit += d != 1;
    if (non_unit > 1) {
      return absl::UnimplementedError(absl::StrCat(
          path,
          ": header field 'fortran_order' is True (only C order is supported; save with "
          "np.ascontiguousarray)"));
    }
  }
  size_t count;
  if (!ElementCount(array.shape, &count) ||
      count > std::numeric_limits<size_t>::max() / ItemSize(array.dtype)) {
    return InvalidArgument(path, ": header field 'shape' ", ShapeStr(array.shape), " is too large");
  }
  const size_t expected = count * ItemSize(array.dtype);
  const size_t data_start = header_start + header_len;
  const size_t found = data.size() - data_start;
  if (found < expected) {
    return DataLoss(path, ": truncated npy data: expected ", expected, " bytes for shape ",
                    ShapeStr(array.shape), " ", NpyDtypeName(array.dtype), ", found ", found);
  }
  array.data_offset = data_start;
  array.data_bytes = expected;
  return array;
}

absl::Status WriteNpy(const std::string& path, const NpyArray& array) {
  size_t count = 0;
  if (!ElementCount(array.shape, &count)) {
    return InvalidArgument(path, ": npy shape ", ShapeStr(array.shape),
                           " has more elements than fit in memory");
  }
  if (array.bytes.size() != count * ItemSize(array.dtype)) {
    return InvalidArgument(path, ": npy array has ", array.bytes.size(), " bytes, but shape ",
                           ShapeStr(array.shape), " ", NpyDtypeName(array.dtype), " needs ",
                           count * ItemSize(array.dtype));
  }
  return WriteRaw(path, array.dtype, array.bytes.data(), count, array.shape);
}

absl::Status WriteNpy(const std::string& path, absl::Span<const float> data,
                      const std::vector<size_t>& shape) {
  return WriteRaw(path, NpyDtype::kFloat32, data.data(), data.size(), shape);
}

absl::Status WriteNpy(const std::string& path, absl::Span<const double> data,
                      const std::vector<size_t>& shape) {
  return WriteRaw(path, NpyDtype::kFloat64, data.data(), data.size(), shape);
}

absl::Status WriteNpy(const std::string& path, absl::Span<const int32_t> data,
                      const std::vector<size_t>& shape) {
  return WriteRaw(path, NpyDtype::kInt32, data.data(), data.size(), shape);
}

absl::Status WriteNpy(const std::string& path, absl::Span<const uint8_t> data,
                      const std::vector<size_t>& shape, bool as_bool) {
  if (as_bool) {
    for (size_t i = 0; i < data.size(); ++i) {
      if (data[i] > 1) {
        return InvalidArgument(path, ": bool npy element ", i, " is ", static_cast<int>(data[i]),
                               " (must be 0 or 1)");
      }
    }
  }
  return WriteRaw(path, as_bool ? NpyDtype::kBool : NpyDtype::kUint8, data.data(), data.size(),
                  shape);
}

}  // namespace ngf::io
