#include "ngf/bridges/rtde.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <utility>

#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "ngf/core/status.h"

namespace ngf::bridges::rtde {
namespace {

constexpr std::pair<FieldType, absl::string_view> kTypeNames[] = {
    {FieldType::kBool, "BOOL"},
    {FieldType::kUint8, "UINT8"},
    {FieldType::kInt32, "INT32"},
    {FieldType::kUint32, "UINT32"},
    {FieldType::kUint64, "UINT64"},
    {FieldType::kDouble, "DOUBLE"},
    {FieldType::kVector3d, "VECTOR3D"},
    {FieldType::kVector6d, "VECTOR6D"},
    {FieldType::kVector6Int32, "VECTOR6INT32"},
    {FieldType::kVector6Uint32, "VECTOR6UINT32"},
};

template <typename T, size_t N>
void WriteArray(ByteWriter& w, const std::array<T, N>& a) {
  for (const T& v : a) {
    if constexpr (std::is_same_v<T, double>) {
      w.Double(v);
    } else if constexpr (std::is_same_v<T, int32_t>) {
      w.I32(v);
    } else {
      w.U32(v);
    }
  }
}

void WriteValue(ByteWriter& w, const FieldValue& value) {
  switch (TypeOf(value)) {
    case FieldType::kBool:
      return w.U8(std::get<bool>(value) ? 1 : 0);
    case FieldType::kUint8:
      return w.U8(std::get<uint8_t>(value));
    case FieldType::kInt32:
      return w.I32(std::get<int32_t>(value));
    case FieldType::kUint32:
      return w.U32(std::get<uint32_t>(value));
    case FieldType::kUint64:
      return w.U64(std::get<uint64_t>(value));
    case FieldType::kDouble:
      return w.Double(std::get<double>(value));
    case FieldType::kVector3d:
      return WriteArray(w, std::get<std::array<double, 3>>(value));
    case FieldType::kVector6d:
      return WriteArray(w, std::get<Vector6d>(value));
    case FieldType::kVector6Int32:
      return WriteArray(w, std::get<std::array<int32_t, 6>>(value));
    case FieldType::kVector6Uint32:
      return WriteArray(w, std::get<std::array<uint32_t, 6>>(value));
  }
}

template <typename T, size_t N>
FieldValue ReadArray(ByteReader& r) {
  std::array<T, N> a{};
  for (T& v : a) {
    if constexpr (std::is_same_v<T, double>) {
      r.Double(&v);
    } else if constexpr (std::is_same_v<T, int32_t>) {
      r.I32(&v);
    } else {
      r.U32(&v);
    }
  }
  return a;
}

template <typename T>
T ReadScalar(ByteReader& r) {
  T v{};
  if constexpr (std::is_same_v<T, bool>) {
    uint8_t u = 0;
    r.U8(&u);
    v = u != 0;
  } else if constexpr (std::is_same_v<T, uint8_t>) {
    r.U8(&v);
  } else if constexpr (std::is_same_v<T, int32_t>) {
    r.I32(&v);
  } else if constexpr (std::is_same_v<T, uint32_t>) {
    r.U32(&v);
  } else if constexpr (std::is_same_v<T, uint64_t>) {
    r.U64(&v);
  } else {
    r.Double(&v);
  }
  return v;
}

// The caller has checked that enough bytes remain.
FieldValue ReadValue(ByteReader& r, FieldType type) {
  switch (type) {
    case FieldType::kBool:
      return ReadScalar<bool>(r);
    case FieldType::kUint8:
      return ReadScalar<uint8_t>(r);
    case FieldType::kInt32:
      return ReadScalar<int32_t>(r);
    case FieldType::kUint32:
      return ReadScalar<uint32_t>(r);
    case FieldType::kUint64:
      return ReadScalar<uint64_t>(r);
    case FieldType::kDouble:
      return ReadScalar<double>(r);
    case FieldType::kVector3d:
      return ReadArray<double, 3>(r);
    case FieldType::kVector6d:
      return ReadArray<double, 6>(r);
    case FieldType::kVector6Int32:
      return ReadArray<int32_t, 6>(r);
    case FieldType::kVector6Uint32:
      return ReadArray<uint32_t, 6>(r);
  }
  return FieldValue(false);
}

}  // namespace

std::string PackageTypeName(uint8_t type) {
  const char* name = nullptr;
  switch (static_cast<PackageType>(type)) {
    case PackageType::kRequestProtocolVersion:
      name = "REQUEST_PROTOCOL_VERSION";
      break;
    case PackageType::kGetUrControlVersion:
      name = "GET_URCONTROL_VERSION";
      break;
    case PackageType::kTextMessage:
      name = "TEXT_MESSAGE";
      break;
    case PackageType::kDataPackage:
      name = "DATA_PACKAGE";
      break;
    case PackageType::kSetupOutputs:
      name = "CONTROL_PACKAGE_SETUP_OUTPUTS";
      break;
    case PackageType::kSetupInputs:
      name = "CONTROL_PACKAGE_SETUP_INPUTS";
      break;
    case PackageType::kStart:
      name = "CONTROL_PACKAGE_START";
      break;
    case PackageType::kPause:
      name = "CONTROL_PACKAGE_PAUSE";
      break;
  }
  if (name == nullptr) return absl::StrCat("unknown type ", type);
  return absl::StrCat(name, " ('", std::string(1, static_cast<char>(type)), "')");
}

void ByteWriter::U16(uint16_t v) {
  U8(static_cast<uint8_t>(v >> 8));
  U8(static_cast<uint8_t>(v));
}
void ByteWriter::U32(uint32_t v) {
  U16(static_cast<uint16_t>(v >> 16));
  U16(static_cast<uint16_t>(v));
}
void ByteWriter::U64(uint64_t v) {
  U32(static_cast<uint32_t>(v >> 32));
  U32(static_cast<uint32_t>(v));
}
void ByteWriter::Double(double v) {
  uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof(bits));
  U64(bits);
}

bool ByteReader::U8(uint8_t* v) {
  if (remaining() < 1) return false;
  *v = static_cast<uint8_t>(data_[pos_++]);
  return true;
}
bool ByteReader::U16(uint16_t* v) {
  if (remaining() < 2) return false;
  uint8_t hi = 0, lo = 0;
  U8(&hi);
  U8(&lo);
  *v = static_cast<uint16_t>((hi << 8) | lo);
  return true;
}
bool ByteReader::U32(uint32_t* v) {
  if (remaining() < 4) return false;
  uint16_t hi = 0, lo = 0;
  U16(&hi);
  U16(&lo);
  *v = (static_cast<uint32_t>(hi) << 16) | lo;
  return true;
}
bool ByteReader::U64(uint64_t* v) {
  if (remaining() < 8) return false;
  uint32_t hi = 0, lo = 0;
  U32(&hi);
  U32(&lo);
  *v = (static_cast<uint64_t>(hi) << 32) | lo;
  return true;
}
bool ByteReader::I32(int32_t* v) {
  uint32_t u = 0;
  if (!U32(&u)) return false;
  *v = static_cast<int32_t>(u);
  return true;
}
bool ByteReader::Double(double* v) {
  uint64_t bits = 0;
  if (!U64(&bits)) return false;
  std::memcpy(v, &bits, sizeof(bits));
  return true;
}
bool ByteReader::Bytes(size_t n, absl::string_view* out) {
  if (remaining() < n) return false;
  *out = data_.substr(pos_, n);
  pos_ += n;
  return true;
}
absl::string_view ByteReader::Rest() {
  absl::string_view rest = data_.substr(pos_);
  pos_ = data_.size();
  return rest;
}

absl::StatusOr<std::string> EncodePackage(PackageType type, absl::string_view payload) {
  if (payload.size() + kHeaderSize > 0xFFFF) {
    return InvalidArgument("RTDE payload of ", payload.size(), " bytes exceeds a package");
  }
  ByteWriter w;
  w.U16(static_cast<uint16_t>(payload.size() + kHeaderSize));
  w.U8(static_cast<uint8_t>(type));
  w.Bytes(payload);
  return w.data();
}

absl::StatusOr<PackageHeader> DecodeHeader(absl::string_view bytes, size_t max_size) {
  ByteReader r(bytes);
  PackageHeader h;
  if (!r.U16(&h.size) || !r.U8(&h.type)) {
    return DataLoss("RTDE package header truncated: ", bytes.size(), " of 3 bytes");
  }
  if (h.size < kHeaderSize) {
    return DataLoss("RTDE package size ", h.size, " is smaller than the 3-byte header (type ",
                    PackageTypeName(h.type), ")");
  }
  if (h.size > max_size) {
    return DataLoss("RTDE package size ", h.size, " exceeds the limit of ", max_size,
                    " bytes (type ", PackageTypeName(h.type), ")");
  }
  return h;
}

absl::StatusOr<FieldType> ParseFieldType(absl::string_view name) {
  for (const auto& [type, type_name] : kTypeNames) {
    if (name == type_name) return type;
  }
  return DataLoss("unknown RTDE data type '", name, "'");
}

absl::string_view FieldTypeName(FieldType type) {
  return kTypeNames[static_cast<size_t>(type)].second;
}

size_t FieldSize(FieldType type) {
  switch (type) {
    case FieldType::kBool:
    case FieldType::kUint8:
      return 1;
    case FieldType::kInt32:
    case FieldType::kUint32:
      return 4;
    case FieldType::kUint64:
    case FieldType::kDouble:
      return 8;
    case FieldType::kVector3d:
    case FieldType::kVector6Int32:
    case FieldType::kVector6Uint32:
      return 24;
    case FieldType::kVector6d:
      return 48;
  }
  return 0;
}

size_t Recipe::ValueBytes() const {
  size_t n = 0;
  for (FieldType t : types) n += FieldSize(t);
  return n;
}

int Recipe::IndexOf(absl::string_view name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

absl::StatusOr<Recipe> ParseSetupReply(absl::string_view payload,
                                       const std::vector<std::string>& names, bool outputs) {
  const char* kind = outputs ? "output" : "input";
  ByteReader r(payload);
  Recipe recipe;
  if (!r.U8(&recipe.id)) return DataLoss("RTDE ", kind, " setup reply is empty");
  const std::vector<std::string> types = absl::StrSplit(r.Rest(), ',');
  if (types.size() != names.size()) {
    return DataLoss("RTDE ", kind, " setup reply has ", types.size(), " types for ", names.size(),
                    " variables: '", absl::StrJoin(types, ","), "'");
  }
  std::vector<std::string> not_found, in_use;
  for (size_t i = 0; i < types.size(); ++i) {
    if (types[i] == "NOT_FOUND") not_found.push_back(names[i]);
    if (types[i] == "IN_USE") in_use.push_back(names[i]);
  }
  if (!not_found.empty()) {
    return NotFound("RTDE ", kind, " variable(s) not found on the controller (NOT_FOUND): ",
                    absl::StrJoin(not_found, ", "));
  }
  if (!in_use.empty()) {
    return FailedPrecondition("RTDE ", kind, " variable(s) in use by another client (IN_USE): ",
                              absl::StrJoin(in_use, ", "));
  }
  for (size_t i = 0; i < types.size(); ++i) {
    absl::StatusOr<FieldType> type = ParseFieldType(types[i]);
    if (!type.ok()) return Annotate(type.status(), absl::StrCat("variable '", names[i], "'"));
    recipe.types.push_back(*type);
  }
  recipe.names = names;
  return recipe;
}

absl::StatusOr<std::string> EncodeDataPayload(const Recipe& recipe,
                                              const std::vector<FieldValue>& values) {
  if (values.size() != recipe.types.size()) {
    return InvalidArgument("recipe ", recipe.id, " has ", recipe.types.size(), " variables, got ",
                           values.size(), " values");
  }
  ByteWriter w;
  w.U8(recipe.id);
  for (size_t i = 0; i < values.size(); ++i) {
    if (TypeOf(values[i]) != recipe.types[i]) {
      return InvalidArgument("value of '", recipe.names[i], "' is ",
                             FieldTypeName(TypeOf(values[i])), ", the recipe says ",
                             FieldTypeName(recipe.types[i]));
    }
    WriteValue(w, values[i]);
  }
  return w.data();
}

absl::StatusOr<std::vector<FieldValue>> DecodeDataValues(const Recipe& recipe,
                                                         absl::string_view bytes) {
  if (bytes.size() != recipe.ValueBytes()) {
    return DataLoss("RTDE data package for recipe ", recipe.id, " carries ", bytes.size(),
                    " value bytes, the recipe needs ", recipe.ValueBytes());
  }
  ByteReader r(bytes);
  std::vector<FieldValue> values;
  values.reserve(recipe.types.size());
  for (FieldType type : recipe.types) values.push_back(ReadValue(r, type));
  return values;
}

absl::StatusOr<TextMessage> DecodeTextMessage(absl::string_view payload) {
  ByteReader r(payload);
  TextMessage m;
  uint8_t n = 0;
  absl::string_view text, source;
  if (!r.U8(&n) || !r.Bytes(n, &text) || !r.U8(&n) || !r.Bytes(n, &source) || !r.U8(&m.level)) {
    return DataLoss("RTDE text message truncated (", payload.size(), " bytes)");
  }
  m.message = std::string(text);
  m.source = std::string(source);
  return m;
}

std::string EncodeTextMessage(const TextMessage& message) {
  ByteWriter w;
  for (const std::string* s : {&message.message, &message.source}) {
    const size_t n = std::min<size_t>(s->size(), 255);
    w.U8(static_cast<uint8_t>(n));
    w.Bytes(absl::string_view(*s).substr(0, n));
  }
  w.U8(message.level);
  return w.data();
}

absl::Status CheckVariableNames(const std::vector<std::string>& names) {
  if (names.empty()) return InvalidArgument("RTDE recipe has no variables");
  size_t bytes = names.size() - 1;
  for (const std::string& name : names) {
    if (name.empty() || name.find_first_of(", \n") != std::string::npos) {
      return InvalidArgument("RTDE variable name '", name, "' is empty or holds ',', ' ' or \\n");
    }
    bytes += name.size();
  }
  if (bytes > kMaxVariableListBytes) {
    return InvalidArgument("RTDE variable list has ", bytes, " bytes, the limit is ",
                           kMaxVariableListBytes);
  }
  return absl::OkStatus();
}

}  // namespace ngf::bridges::rtde
