#include "ngf/io/ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "file_util.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"

namespace ngf::io {
namespace {

using internal::Av;

static_assert(std::endian::native == std::endian::little,
              "binary PLY reading assumes a little-endian host");

// ---------------------------------------------------------------------------
// Header model.

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(std::string_view s, PlyType* t) {
  struct Entry {
    const char* name;
    PlyType type;
  };
  static constexpr Entry kTypes[] = {
      {"char", PlyType::kInt8},       {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},     {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},   {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},     {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},   {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64},
  };
  for (const Entry& e : kTypes) {
    if (s == e.name) {
      *t = e.type;
      return true;
    }
  }
  return false;
}

size_t TypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool IsFloatType(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }

// Integer range of a PLY integer type.
void IntRange(PlyType t, int64_t* lo, int64_t* hi) {
  switch (t) {
    case PlyType::kInt8:
      *lo = -128, *hi = 127;
      return;
    case PlyType::kUint8:
      *lo = 0, *hi = 255;
      return;
    case PlyType::kInt16:
      *lo = -32768, *hi = 32767;
      return;
    case PlyType::kUint16:
      *lo = 0, *hi = 65535;
      return;
    case PlyType::kInt32:
      *lo = std::numeric_limits<int32_t>::min(), *hi = std::numeric_limits<int32_t>::max();
      return;
    case PlyType::kUint32:
      *lo = 0, *hi = std::numeric_limits<uint32_t>::max();
      return;
    default:
      *lo = std::numeric_limits<int64_t>::min(), *hi = std::numeric_limits<int64_t>::max();
      return;
  }
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;  // lists only
  PlyType type = PlyType::kFloat32;      // scalar type or list value type
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;

  bool HasLists() const {
    return std::any_of(props.begin(), props.end(), [](const PlyProperty& p) { return p.is_list; });
  }
  // Bytes per element in binary when there are no lists; otherwise the minimum.
  size_t MinBinarySize() const {
    size_t s = 0;
    for (const PlyProperty& p : props) s += p.is_list ? TypeSize(p.count_type) : TypeSize(p.type);
    return s;
  }
};

enum class Encoding { kAscii, kBinaryLE };

struct PlyHeader {
  Encoding encoding = Encoding::kAscii;
  std::vector<PlyElement> elements;
  size_t data_offset = 0;  // first byte after the header
};

// Splits a header line into whitespace-separated words.
std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t start = i;
    while (i < line.size() && !(line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// An element with a count but no properties would take no bytes to "read" any number of times
// (2^64 loop turns in ascii). Every other declared count is checked against the bytes present
// where its element is read, before allocating.
absl::Status CheckElementsHaveProperties(const PlyHeader& header, const std::string& path) {
  for (const PlyElement& e : header.elements) {
    if (e.count > 0 && e.props.empty()) {
      return InvalidArgument(path, ": PLY element '", e.name, "' declares ", e.count,
                             " entries but no properties");
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<PlyHeader> ParseHeader(std::string_view data, const std::string& path) {
  PlyHeader header;
  size_t pos = 0;
  int line_no = 0;
  bool saw_format = false;
  bool saw_end = false;
  while (pos < data.size()) {
    const size_t nl = data.find('\n', pos);
    if (nl == std::string_view::npos) break;
    const std::string_view line = data.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    const std::vector<std::string_view> w = SplitWords(line);
    auto error = [&](const auto&... args) {
      return InvalidArgument(path, ": PLY header line ", line_no, ": ", args...);
    };
    if (line_no == 1) {
      if (w.size() != 1 || w[0] != "ply") {
        return InvalidArgument(path, ": not a PLY file (first line is not 'ply')");
      }
      continue;
    }
    if (w.empty()) continue;
    const std::string_view key = w[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (w.size() != 3) return error("expected 'format <encoding> 1.0'");
      if (w[1] == "ascii") {
        header.encoding = Encoding::kAscii;
      } else if (w[1] == "binary_little_endian") {
        header.encoding = Encoding::kBinaryLE;
      } else if (w[1] == "binary_big_endian") {
        return absl::UnimplementedError(
            absl::StrCat(path,
                         ": binary_big_endian PLY is not supported (ascii and "
                         "binary_little_endian are)"));
      } else {
        return error("unknown format '", Av(w[1]), "'");
      }
      if (w[2] != "1.0") return error("unsupported PLY version '", Av(w[2]), "'");
      saw_format = true;
    } else if (key == "element") {
      if (w.size() != 3) return error("expected 'element <name> <count>'");
      PlyElement e;
      e.name = std::string(w[1]);
      const auto [ptr, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || ptr != w[2].data() + w[2].size()) {
        return error("bad count '", Av(w[2]), "' for element '", e.name, "'");
      }
      for (const PlyElement& other : header.elements) {
        if (other.name == e.name) return error("duplicate element '", e.name, "'");
      }
      header.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (header.elements.empty()) return error("property before any element");
      PlyElement& e = header.elements.back();
      PlyProperty p;
      if (w.size() >= 2 && w[1] == "list") {
        if (w.size() != 5) return error("expected 'property list <count type> <type> <name>'");
        p.is_list = true;
        if (!ParsePlyType(w[2], &p.count_type)) return error("unknown type '", Av(w[2]), "'");
        if (!ParsePlyType(w[3], &p.type)) return error("unknown type '", Av(w[3]), "'");
        if (IsFloatType(p.count_type)) {
          return error("list count type of '", Av(w[4]), "' must be an integer type, found '",
                       Av(w[2]), "'");
        }
        p.name = std::string(w[4]);
      } else {
        if (w.size() != 3) return error("expected 'property <type> <name>'");
        if (!ParsePlyType(w[1], &p.type)) return error("unknown type '", Av(w[1]), "'");
        p.name = std::string(w[2]);
      }
      for (const PlyProperty& other : e.props) {
        if (other.name == p.name) {
          return error("duplicate property '", p.name, "' in element '", e.name, "'");
        }
      }
      e.props.push_back(std::move(p));
    } else if (key == "end_header") {
      saw_end = true;
      break;
    } else {
      return error("unknown keyword '", Av(key), "'");
    }
  }
  if (!saw_end) return InvalidArgument(path, ": PLY header has no end_header line");
  if (!saw_format) return InvalidArgument(path, ": PLY header has no format line");
  header.data_offset = pos;
  NGF_RETURN_IF_ERROR(CheckElementsHaveProperties(header, path));
  return header;
}

// ---------------------------------------------------------------------------
// Data sources: binary little-endian and ascii, with the same interface.

enum class ReadResult { kOk, kEof, kBad };

template <typename T>
T LoadLE(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// Loads one little-endian value of type `t` and converts it to R.
template <typename R>
R LoadAs(const char* p, PlyType t) {
  switch (t) {
    case PlyType::kInt8:
      return static_cast<R>(LoadLE<int8_t>(p));
    case PlyType::kUint8:
      return static_cast<R>(LoadLE<uint8_t>(p));
    case PlyType::kInt16:
      return static_cast<R>(LoadLE<int16_t>(p));
    case PlyType::kUint16:
      return static_cast<R>(LoadLE<uint16_t>(p));
    case PlyType::kInt32:
      return static_cast<R>(LoadLE<int32_t>(p));
    case PlyType::kUint32:
      return static_cast<R>(LoadLE<uint32_t>(p));
    case PlyType::kFloat32:
      return static_cast<R>(LoadLE<float>(p));
    case PlyType::kFloat64:
      return static_cast<R>(LoadLE<double>(p));
  }
  return R(0);
}

double LoadAsDouble(const char* p, PlyType t) { return LoadAs<double>(p, t); }

int64_t LoadAsInt(const char* p, PlyType t) {
  // Float index types are read through ReadDouble.
  if (t == PlyType::kFloat32 || t == PlyType::kFloat64) return 0;
  return LoadAs<int64_t>(p, t);
}

class BinarySource {
 public:
  BinarySource(const char* begin, const char* end) : p_(begin), end_(end) {}

  size_t remaining() const { return static_cast<size_t>(end_ - p_); }
  const char* cursor() const { return p_; }
  void Advance(size_t n) { p_ += n; }

  ReadResult ReadDouble(PlyType t, double* v) {
    const size_t n = TypeSize(t);
    if (remaining() < n) return ReadResult::kEof;
    *v = LoadAsDouble(p_, t);
    p_ += n;
    return ReadResult::kOk;
  }
  ReadResult ReadInt(PlyType t, int64_t* v) {
    if (IsFloatType(t)) {
      double d;
      const ReadResult r = ReadDouble(t, &d);
      if (r != ReadResult::kOk) return r;
      if (!(std::abs(d) < 9e15) || d != std::floor(d)) return ReadResult::kBad;
      *v = static_cast<int64_t>(d);
      return ReadResult::kOk;
    }
    const size_t n = TypeSize(t);
    if (remaining() < n) return ReadResult::kEof;
    *v = LoadAsInt(p_, t);
    p_ += n;
    return ReadResult::kOk;
  }
  ReadResult Skip(PlyType t, uint64_t count = 1) {
    if (count > remaining() / TypeSize(t)) return ReadResult::kEof;  // no overflowing product
    p_ += TypeSize(t) * count;
    return ReadResult::kOk;
  }
  std::string LastToken() const { return ""; }
  // The most values of type `t` the rest of the data can hold.
  uint64_t MaxValues(PlyType t) const { return remaining() / TypeSize(t); }

 private:
  const char* p_;
  const char* end_;
};

class AsciiSource {
 public:
  AsciiSource(const char* begin, const char* end) : p_(begin), end_(end) {}

  size_t remaining() const { return static_cast<size_t>(end_ - p_); }

  ReadResult ReadDouble(PlyType t, double* v) {
    if (!IsFloatType(t)) {
      int64_t i;
      const ReadResult r = ReadInt(t, &i);
      *v = static_cast<double>(i);
      return r;
    }
    if (!NextToken()) return ReadResult::kEof;
    const char* b = token_.data();
    const char* e = b + token_.size();
    if (b != e && *b == '+') ++b;
    const auto [ptr, ec] = std::from_chars(b, e, *v);
    if (ptr != e) return ReadResult::kBad;
    if (ec == std::errc::result_out_of_range) {
      // Denormal underflow or overflow: fall back to strtod semantics.
      *v = std::strtod(std::string(token_).c_str(), nullptr);
    } else if (ec != std::errc()) {
      return ReadResult::kBad;
    }
    return ReadResult::kOk;
  }
  ReadResult ReadInt(PlyType t, int64_t* v) {
    if (!NextToken()) return ReadResult::kEof;
    const char* b = token_.data();
    const char* e = b + token_.size();
    if (b != e && *b == '+') ++b;
    const auto [ptr, ec] = std::from_chars(b, e, *v);
    if (ec != std::errc() || ptr != e) {
      // Accept integral values written as floats ("3.0").
      double d;
      const auto [ptr2, ec2] = std::from_chars(token_.data(), e, d);
      if (ec2 != std::errc() || ptr2 != e || d != std::floor(d) || !(std::abs(d) < 9e15)) {
        return ReadResult::kBad;
      }
      *v = static_cast<int64_t>(d);
    }
    if (!IsFloatType(t)) {
      int64_t lo, hi;
      IntRange(t, &lo, &hi);
      if (*v < lo || *v > hi) return ReadResult::kBad;
    }
    return ReadResult::kOk;
  }
  ReadResult Skip(PlyType /*t*/, uint64_t count = 1) {
    for (uint64_t i = 0; i < count; ++i) {
      if (!NextToken()) return ReadResult::kEof;
    }
    return ReadResult::kOk;
  }
  std::string LastToken() const { return std::string(token_); }
  // The most values the rest of the text can hold (one character and a separator each).
  uint64_t MaxValues(PlyType /*t*/) const { return remaining() / 2 + 1; }

 private:
  static bool IsSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
  }
  bool NextToken() {
    while (p_ < end_ && IsSpace(*p_)) ++p_;
    if (p_ == end_) return false;
    const char* start = p_;
    while (p_ < end_ && !IsSpace(*p_)) ++p_;
    token_ = std::string_view(start, static_cast<size_t>(p_ - start));
    return true;
  }

  const char* p_;
  const char* end_;
  std::string_view token_;
};

// ---------------------------------------------------------------------------
// Element readers.

enum class Role { kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue, kAlpha, kScalar, kList };

Role VertexRole(const PlyProperty& p) {
  if (p.is_list) return Role::kList;
  const std::string& n = p.name;
  if (n == "x") return Role::kX;
  if (n == "y") return Role::kY;
  if (n == "z") return Role::kZ;
  if (n == "nx") return Role::kNx;
  if (n == "ny") return Role::kNy;
  if (n == "nz") return Role::kNz;
  if (n == "red" || n == "diffuse_red") return Role::kRed;
  if (n == "green" || n == "diffuse_green") return Role::kGreen;
  if (n == "blue" || n == "diffuse_blue") return Role::kBlue;
  if (n == "alpha" || n == "diffuse_alpha") return Role::kAlpha;
  return Role::kScalar;
}

uint8_t ToColorByte(double v, PlyType t) {
  if (IsFloatType(t)) v *= 255.0;  // float colours are in [0, 1]
  if (!(v > 0)) return 0;
  if (v >= 255) return 255;
  return static_cast<uint8_t>(std::lround(v));
}

struct VertexField {
  Role role;
  PlyType type;
  PlyType count_type;
  size_t offset;     // byte offset in a fixed-size binary element
  int scalar_index;  // index into mesh.vertex_scalars for kScalar
};

class PlyReader {
 public:
  PlyReader(const std::string& path, const PlyHeader& header, TriangleMesh* mesh)
      : path_(path), header_(header), mesh_(mesh) {}

  absl::Status Read(std::string_view data) {
    const PlyElement* vertex = nullptr;
    for (const PlyElement& e : header_.elements) {
      if (e.name == "vertex") vertex = &e;
    }
    if (vertex == nullptr) return InvalidArgument(path_, ": PLY file has no vertex element");
    if (vertex->count > std::numeric_limits<uint32_t>::max()) {
      return InvalidArgument(path_, ": too many vertices (", vertex->count, ")");
    }
    num_vertices_ = vertex->count;
    NGF_RETURN_IF_ERROR(PrepareVertexFields(*vertex));

    const char* begin = data.data() + header_.data_offset;
    const char* end = data.data() + data.size();
    if (header_.encoding == Encoding::kBinaryLE) {
      BinarySource src(begin, end);
      for (const PlyElement& e : header_.elements) NGF_RETURN_IF_ERROR(ReadElement(e, src));
    } else {
      AsciiSource src(begin, end);
      for (const PlyElement& e : header_.elements) NGF_RETURN_IF_ERROR(ReadElement(e, src));
    }
    return absl::OkStatus();
  }

 private:
  absl::Status PrepareVertexFields(const PlyElement& e) {
    bool has[static_cast<int>(Role::kList) + 1] = {};
    size_t offset = 0;
    for (const PlyProperty& p : e.props) {
      VertexField f{VertexRole(p), p.type, p.count_type, offset, -1};
      if (f.role == Role::kScalar) {
        f.scalar_index = static_cast<int>(mesh_->vertex_scalars.size());
        mesh_->vertex_scalars.emplace_back(p.name, std::vector<float>());
      }
      has[static_cast<int>(f.role)] = true;
      offset += p.is_list ? 0 : TypeSize(p.type);
      fields_.push_back(f);
    }
    for (const char* axis : {"x", "y", "z"}) {
      const Role r = axis[0] == 'x' ? Role::kX : axis[0] == 'y' ? Role::kY : Role::kZ;
      if (!has[static_cast<int>(r)]) {
        return InvalidArgument(path_, ": vertex element has no '", axis, "' property");
      }
    }
    has_normals_ = has[static_cast<int>(Role::kNx)] || has[static_cast<int>(Role::kNy)] ||
                   has[static_cast<int>(Role::kNz)];
    has_colors_ = has[static_cast<int>(Role::kRed)] || has[static_cast<int>(Role::kGreen)] ||
                  has[static_cast<int>(Role::kBlue)];
    fixed_stride_ = e.HasLists() ? 0 : offset;
    return absl::OkStatus();
  }

  template <typename Src>
  absl::Status ReadElement(const PlyElement& e, Src& src) {
    if (e.name == "vertex") return ReadVertices(e, src);
    if (e.name == "face") return ReadFaces(e, src);
    return SkipElement(e, src);
  }

  absl::Status Truncated(const PlyElement& e, uint64_t index) const {
    return DataLoss(path_, ": truncated ", e.name, " data at ", e.name, " ", index, " of ",
                    e.count);
  }
  template <typename Src>
  absl::Status Failure(ReadResult r, const PlyElement& e, uint64_t index, const PlyProperty& p,
                       const Src& src) const {
    if (r == ReadResult::kEof) return Truncated(e, index);
    return DataLoss(path_, ": bad value '", src.LastToken(), "' for property '", p.name, "' of ",
                    e.name, " ", index, " of ", e.count);
  }

  void StoreVertexValue(const VertexField& f, double v, size_t i) {
    switch (f.role) {
      case Role::kX:
        mesh_->vertices[i].x() = static_cast<float>(v);
        break;
      case Role::kY:
        mesh_->vertices[i].y() = static_cast<float>(v);
        break;
      case Role::kZ:
        mesh_->vertices[i].z() = static_cast<float>(v);
        break;
      case Role::kNx:
        mesh_->normals[i].x() = static_cast<float>(v);
        break;
      case Role::kNy:
        mesh_->normals[i].y() = static_cast<float>(v);
        break;
      case Role::kNz:
        mesh_->normals[i].z() = static_cast<float>(v);
        break;
      case Role::kRed:
        mesh_->colors[i].r = ToColorByte(v, f.type);
        break;
      case Role::kGreen:
        mesh_->colors[i].g = ToColorByte(v, f.type);
        break;
      case Role::kBlue:
        mesh_->colors[i].b = ToColorByte(v, f.type);
        break;
      case Role::kScalar:
        mesh_->vertex_scalars[f.scalar_index].second[i] = static_cast<float>(v);
        break;
      case Role::kAlpha:
      case Role::kList:
        break;
    }
  }

  void ResizeVertexArrays(size_t n) {
    mesh_->vertices.resize(n, Vec3f::Zero());
    if (has_normals_) mesh_->normals.resize(n, Vec3f::Zero());
    if (has_colors_) mesh_->colors.resize(n);
    for (auto& [name, values] : mesh_->vertex_scalars) values.resize(n, 0.0f);
  }

  template <typename Src>
  absl::Status ReadVertices(const PlyElement& e, Src& src) {
    const size_t n = static_cast<size_t>(e.count);
    if constexpr (std::is_same_v<Src, BinarySource>) {
      if (fixed_stride_ > 0) return ReadVerticesFixed(e, src);
    }
    // Generic path: grow as elements are read so that a lying count cannot
    // force a huge allocation.
    const size_t min_size = std::max<size_t>(1, e.props.size());
    ResizeVertexArrays(std::min(n, src.remaining() / min_size + 1));
    for (size_t i = 0; i < n; ++i) {
      if (i >= mesh_->vertices.size()) ResizeVertexArrays(std::min(n, 2 * i + 16));
      for (size_t k = 0; k < fields_.size(); ++k) {
        const VertexField& f = fields_[k];
        ReadResult r;
        if (f.role == Role::kList) {
          int64_t count = 0;
          r = src.ReadInt(f.count_type, &count);
          if (r == ReadResult::kOk && count < 0) r = ReadResult::kBad;
          if (r == ReadResult::kOk) r = src.Skip(f.type, static_cast<uint64_t>(count));
        } else {
          double v = 0;
          r = src.ReadDouble(f.type, &v);
          if (r == ReadResult::kOk) StoreVertexValue(f, v, i);
        }
        if (r != ReadResult::kOk) return Failure(r, e, i, e.props[k], src);
      }
    }
    ResizeVertexArrays(n);
    return absl::OkStatus();
  }

  absl::Status ReadVerticesFixed(const PlyElement& e, BinarySource& src) {
    const size_t n = static_cast<size_t>(e.count);
    const size_t stride = fixed_stride_;
    const size_t available = src.remaining() / stride;
    if (available < n) return Truncated(e, available);
    ResizeVertexArrays(n);
    const char* base = src.cursor();
    // Fast path for the common float x, y, z prefix.
    const bool xyz_float_prefix =
        fields_.size() >= 3 && fields_[0].role == Role::kX && fields_[1].role == Role::kY &&
        fields_[2].role == Role::kZ && fields_[0].type == PlyType::kFloat32 &&
        fields_[1].type == PlyType::kFloat32 && fields_[2].type == PlyType::kFloat32;
    const size_t first_generic = xyz_float_prefix ? 3 : 0;
    for (size_t i = 0; i < n; ++i) {
      const char* p = base + i * stride;
      if (xyz_float_prefix) std::memcpy(mesh_->vertices[i].data(), p, 3 * sizeof(float));
      for (size_t k = first_generic; k < fields_.size(); ++k) {
        const VertexField& f = fields_[k];
        if (f.role == Role::kRed && f.type == PlyType::kUint8) {
          mesh_->colors[i].r = static_cast<uint8_t>(p[f.offset]);
        } else if (f.role == Role::kGreen && f.type == PlyType::kUint8) {
          mesh_->colors[i].g = static_cast<uint8_t>(p[f.offset]);
        } else if (f.role == Role::kBlue && f.type == PlyType::kUint8) {
          mesh_->colors[i].b = static_cast<uint8_t>(p[f.offset]);
        } else {
          StoreVertexValue(f, LoadAsDouble(p + f.offset, f.type), i);
        }
      }
    }
    src.Advance(n * stride);
    return absl::OkStatus();
  }

  template <typename Src>
  absl::Status ReadFaces(const PlyElement& e, Src& src) {
    int list_index = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const PlyProperty& p = e.props[k];
      if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        list_index = static_cast<int>(k);
        break;
      }
    }
    if (list_index < 0) {
      return InvalidArgument(path_, ": face element has no 'vertex_indices' list property");
    }
    const PlyProperty& list = e.props[list_index];
    if (IsFloatType(list.type)) {
      return InvalidArgument(path_, ": face vertex_indices must have an integer index type");
    }
    const size_t n = static_cast<size_t>(e.count);
    std::vector<Triangle>& faces = mesh_->faces;
    faces.reserve(faces.size() + std::min(n, src.remaining() / 2 + 1));
    const uint64_t nv = num_vertices_;
    std::vector<uint32_t> poly;
    for (size_t i = 0; i < n; ++i) {
      for (size_t k = 0; k < e.props.size(); ++k) {
        const PlyProperty& p = e.props[k];
        if (static_cast<int>(k) != list_index) {
          ReadResult r;
          if (p.is_list) {
            int64_t count = 0;
            r = src.ReadInt(p.count_type, &count);
            if (r == ReadResult::kOk && count < 0) r = ReadResult::kBad;
            if (r == ReadResult::kOk) r = src.Skip(p.type, static_cast<uint64_t>(count));
          } else {
            r = src.Skip(p.type);
          }
          if (r != ReadResult::kOk) return Failure(r, e, i, p, src);
          continue;
        }
        int64_t count = 0;
        ReadResult r = src.ReadInt(p.count_type, &count);
        if (r == ReadResult::kOk && count < 0) r = ReadResult::kBad;
        if (r != ReadResult::kOk) return Failure(r, e, i, p, src);
        // A declared count is checked against the data present before anything is allocated.
        if (static_cast<uint64_t>(count) > src.MaxValues(p.type)) {
          return DataLoss(path_, ": face ", i, " declares ", count, " vertex indices, more than ",
                          "the rest of the file holds");
        }
        poly.resize(static_cast<size_t>(count));
        for (int64_t j = 0; j < count; ++j) {
          int64_t idx = 0;
          r = src.ReadInt(p.type, &idx);
          if (r != ReadResult::kOk) return Failure(r, e, i, p, src);
          if (idx < 0 || static_cast<uint64_t>(idx) >= nv) {
            return DataLoss(path_, ": face ", i, " vertex index ", idx, " out of range (", nv,
                            " vertices)");
          }
          poly[j] = static_cast<uint32_t>(idx);
        }
        for (size_t j = 1; j + 1 < poly.size(); ++j) {
          faces.push_back(Triangle{poly[0], poly[j], poly[j + 1]});
        }
      }
    }
    return absl::OkStatus();
  }

  template <typename Src>
  absl::Status SkipElement(const PlyElement& e, Src& src) {
    if constexpr (std::is_same_v<Src, BinarySource>) {
      if (!e.HasLists()) {
        const size_t stride = e.MinBinarySize();
        if (stride == 0) return absl::OkStatus();
        const uint64_t available = src.remaining() / stride;
        if (available < e.count) return Truncated(e, available);
        src.Advance(static_cast<size_t>(e.count * stride));
        return absl::OkStatus();
      }
    }
    for (uint64_t i = 0; i < e.count; ++i) {
      for (const PlyProperty& p : e.props) {
        ReadResult r;
        if (p.is_list) {
          int64_t count = 0;
          r = src.ReadInt(p.count_type, &count);
          if (r == ReadResult::kOk && count < 0) r = ReadResult::kBad;
          if (r == ReadResult::kOk) r = src.Skip(p.type, static_cast<uint64_t>(count));
        } else {
          r = src.Skip(p.type);
        }
        if (r != ReadResult::kOk) return Failure(r, e, i, p, src);
      }
    }
    return absl::OkStatus();
  }

  const std::string& path_;
  const PlyHeader& header_;
  TriangleMesh* mesh_;
  std::vector<VertexField> fields_;
  uint64_t num_vertices_ = 0;
  bool has_normals_ = false;
  bool has_colors_ = false;
  size_t fixed_stride_ = 0;
};

// ---------------------------------------------------------------------------
// Writing.

bool IsReservedVertexName(const std::string& n) {
  static const char* const kReserved[] = {"x",  "y",   "z",     "nx",   "ny",
                                          "nz", "red", "green", "blue", "alpha"};
  for (const char* r : kReserved) {
    if (n == r) return true;
  }
  return false;
}

absl::Status CheckScalarNames(const TriangleMesh& mesh, const std::string& path) {
  for (size_t k = 0; k < mesh.vertex_scalars.size(); ++k) {
    const std::string& name = mesh.vertex_scalars[k].first;
    if (name.empty()) return InvalidArgument(path, ": vertex scalar ", k, " has an empty name");
    for (char c : name) {
      if (static_cast<unsigned char>(c) <= ' ' || c == 127) {
        return InvalidArgument(path, ": vertex scalar name '", name,
                               "' contains whitespace or control characters");
      }
    }
    if (IsReservedVertexName(name)) {
      return InvalidArgument(path, ": vertex scalar name '", name,
                             "' collides with a standard vertex property");
    }
    for (size_t j = 0; j < k; ++j) {
      if (mesh.vertex_scalars[j].first == name) {
        return InvalidArgument(path, ": duplicate vertex scalar name '", name, "'");
      }
    }
  }
  return absl::OkStatus();
}

void AppendFloat(std::string* out, float v) {
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  if (ec == std::errc()) {
    out->append(buf, ptr);
  } else {
    out->append("0");
  }
}

void AppendUint(std::string* out, uint64_t v) {
  char buf[24];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  out->append(buf, ptr);
}

std::string MakeHeader(const TriangleMesh& mesh, PlyFormat format) {
  std::string h = "ply\n";
  h += format == PlyFormat::kAscii ? "format ascii 1.0\n" : "format binary_little_endian 1.0\n";
  h += "comment written by ngf\n";
  absl::StrAppend(&h, "element vertex ", mesh.vertices.size(), "\n");
  h += "property float x\nproperty float y\nproperty float z\n";
  if (mesh.has_normals()) h += "property float nx\nproperty float ny\nproperty float nz\n";
  if (mesh.has_colors()) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& [name, values] : mesh.vertex_scalars) {
    absl::StrAppend(&h, "property float ", name, "\n");
  }
  if (!mesh.faces.empty()) {
    absl::StrAppend(&h, "element face ", mesh.faces.size(), "\n");
    h += "property list uchar uint vertex_indices\n";
  }
  h += "end_header\n";
  return h;
}

template <typename T>
char* StoreLE(char* p, const T& v) {
  std::memcpy(p, &v, sizeof(T));
  return p + sizeof(T);
}

// Positions must be finite and within kMaxPlyCoordinate, normals finite: a NaN or a 1e20
// vertex would otherwise reach Embree's BVH builder (which asserts) or the field's bounds.
absl::Status CheckVertexValues(const TriangleMesh& mesh, const std::string& path) {
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vec3f& v = mesh.vertices[i];
    for (int k = 0; k < 3; ++k) {
      if (!(std::abs(v[k]) <= kMaxPlyCoordinate)) {
        return DataLoss(path, ": vertex ", i, " coordinate ", std::string(1, "xyz"[k]), " = ", v[k],
                        " is not finite or beyond +-", kMaxPlyCoordinate);
      }
    }
  }
  for (size_t i = 0; i < mesh.normals.size(); ++i) {
    if (!mesh.normals[i].allFinite()) {
      return DataLoss(path, ": vertex ", i, " normal (", mesh.normals[i].x(), ", ",
                      mesh.normals[i].y(), ", ", mesh.normals[i].z(), ") is not finite");
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TriangleMesh> ParsePly(std::string_view data, const std::string& name) {
  NGF_ASSIGN_OR_RETURN(const PlyHeader header, ParseHeader(data, name));
  TriangleMesh mesh;
  PlyReader reader(name, header, &mesh);
  NGF_RETURN_IF_ERROR(reader.Read(data));
  NGF_RETURN_IF_ERROR(CheckVertexValues(mesh, name));
  return mesh;
}

absl::StatusOr<TriangleMesh> ReadPly(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string data, ReadFile(path));
  return ParsePly(data, path);
}

absl::Status WritePly(const std::string& path, const TriangleMesh& mesh, PlyFormat format) {
  auto bytes = EncodePly(mesh, format, path);
  if (!bytes.ok()) return bytes.status();
  return WriteFileAtomic(path, *bytes);
}

absl::StatusOr<std::string> EncodePly(const TriangleMesh& mesh, PlyFormat format,
                                      const std::string& name) {
  const std::string& path = name;
  NGF_RETURN_IF_ERROR(Annotate(mesh.Validate(), path));
  NGF_RETURN_IF_ERROR(CheckScalarNames(mesh, path));
  const size_t n = mesh.vertices.size();
  const bool normals = mesh.has_normals();
  const bool colors = mesh.has_colors();
  std::string out = MakeHeader(mesh, format);

  if (format == PlyFormat::kBinaryLittleEndian) {
    const size_t stride =
        12 + (normals ? 12 : 0) + (colors ? 3 : 0) + 4 * mesh.vertex_scalars.size();
    const size_t header_size = out.size();
    out.resize(header_size + n * stride + mesh.faces.size() * 13);
    char* p = out.data() + header_size;
    for (size_t i = 0; i < n; ++i) {
      p = static_cast<char*>(std::memcpy(p, mesh.vertices[i].data(), 12)) + 12;
      if (normals) p = static_cast<char*>(std::memcpy(p, mesh.normals[i].data(), 12)) + 12;
      if (colors) {
        *p++ = static_cast<char>(mesh.colors[i].r);
        *p++ = static_cast<char>(mesh.colors[i].g);
        *p++ = static_cast<char>(mesh.colors[i].b);
      }
      for (const auto& [name, values] : mesh.vertex_scalars) p = StoreLE(p, values[i]);
    }
    for (const Triangle& f : mesh.faces) {
      *p++ = 3;
      p = static_cast<char*>(std::memcpy(p, f.data(), 12)) + 12;
    }
  } else {
    out.reserve(out.size() + n * 40 + mesh.faces.size() * 24);
    for (size_t i = 0; i < n; ++i) {
      const Vec3f& v = mesh.vertices[i];
      AppendFloat(&out, v.x());
      out += ' ';
      AppendFloat(&out, v.y());
      out += ' ';
      AppendFloat(&out, v.z());
      if (normals) {
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          AppendFloat(&out, mesh.normals[i][k]);
        }
      }
      if (colors) {
        for (uint8_t c : {mesh.colors[i].r, mesh.colors[i].g, mesh.colors[i].b}) {
          out += ' ';
          AppendUint(&out, c);
        }
      }
      for (const auto& [name, values] : mesh.vertex_scalars) {
        out += ' ';
        AppendFloat(&out, values[i]);
      }
      out += '\n';
    }
    for (const Triangle& f : mesh.faces) {
      out += '3';
      for (uint32_t idx : f) {
        out += ' ';
        AppendUint(&out, idx);
      }
      out += '\n';
    }
  }
  return out;
}

}  // namespace ngf::io
