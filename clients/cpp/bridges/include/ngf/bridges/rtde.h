// A thin client of the Universal Robots Real-Time Data Exchange (RTDE, TCP port 30004),
// protocol version 2, plus the wire format it shares with the test fakes.
//
// Wire format (all integers and doubles big-endian): every package is
//   uint16 size (the whole package, including this 3-byte header) | uint8 type | payload.
// Types are ASCII codes (PackageType). Replies to requests carry the request's type:
//   'V' payload uint16 version        → uint8 accepted
//   'v' (empty)                       → uint32 major, minor, bugfix, build
//   'O' double frequency + "a,b,c"    → uint8 recipe id + "TYPE,TYPE,…" (NOT_FOUND per unknown)
//   'I' "a,b,c"                       → uint8 recipe id + "TYPE,…" (IN_USE if taken)
//   'S' / 'P' (empty)                 → uint8 accepted
//   'U' uint8 recipe id + the recipe's values in order (both directions)
//   'M' uint8 n + message, uint8 n + source, uint8 warning level (controller → client)
// Value sizes: BOOL, UINT8 1; INT32, UINT32 4; UINT64, DOUBLE 8; VECTOR3D 24; VECTOR6D 48;
// VECTOR6INT32, VECTOR6UINT32 24. Poses (actual_TCP_pose) are VECTOR6D [x, y, z, rx, ry, rz]:
// metres and a rotation vector (axis × angle, radians) in the robot base frame.
//
// Every received size, type, recipe id and payload length is checked before use: a package size
// below 3 or above RtdeClientOptions::max_package_size, a truncated or overlong payload, or an
// unknown recipe id give DataLoss naming the value; a closed connection gives Unavailable; a
// reply that does not arrive in time gives DeadlineExceeded. No function throws.
//
// Thread safety: an RtdeClient is used by one thread at a time. The free functions are
// thread-safe.
#ifndef NGF_BRIDGES_RTDE_H_
#define NGF_BRIDGES_RTDE_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "ngf/bridges/ur_socket.h"

namespace ngf::bridges::rtde {

enum class PackageType : uint8_t {
  kRequestProtocolVersion = 'V',  // 86
  kGetUrControlVersion = 'v',     // 118
  kTextMessage = 'M',             // 77
  kDataPackage = 'U',             // 85
  kSetupOutputs = 'O',            // 79
  kSetupInputs = 'I',             // 73
  kStart = 'S',                   // 83
  kPause = 'P',                   // 80
};
// "REQUEST_PROTOCOL_VERSION ('V')"; "unknown type 42" for other codes.
std::string PackageTypeName(uint8_t type);

inline constexpr size_t kHeaderSize = 3;
inline constexpr uint16_t kProtocolVersion = 2;
inline constexpr size_t kDefaultMaxPackageSize = 16384;
inline constexpr size_t kMaxVariableListBytes = 2048;  // the controller's limit on names

// Big-endian serialisation.
class ByteWriter {
 public:
  void U8(uint8_t v) { data_.push_back(static_cast<char>(v)); }
  void U16(uint16_t v);
  void U32(uint32_t v);
  void U64(uint64_t v);
  void I32(int32_t v) { U32(static_cast<uint32_t>(v)); }
  void Double(double v);
  void Bytes(absl::string_view bytes) { data_.append(bytes.data(), bytes.size()); }
  const std::string& data() const { return data_; }

 private:
  std::string data_;
};

// Big-endian parsing; every read returns false (and reads nothing) when too few bytes remain.
class ByteReader {
 public:
  explicit ByteReader(absl::string_view data) : data_(data) {}
  bool U8(uint8_t* v);
  bool U16(uint16_t* v);
  bool U32(uint32_t* v);
  bool U64(uint64_t* v);
  bool I32(int32_t* v);
  bool Double(double* v);
  bool Bytes(size_t n, absl::string_view* out);
  size_t remaining() const { return data_.size() - pos_; }
  absl::string_view Rest();  // the remaining bytes, consumed

 private:
  absl::string_view data_;
  size_t pos_ = 0;
};

// Header + payload. InvalidArgument when the package would exceed 65535 bytes.
absl::StatusOr<std::string> EncodePackage(PackageType type, absl::string_view payload);

struct PackageHeader {
  uint16_t size = 0;  // the whole package, header included
  uint8_t type = 0;
};
// Decodes the first 3 bytes; DataLoss when fewer, or when size < 3 or size > max_size.
absl::StatusOr<PackageHeader> DecodeHeader(absl::string_view bytes,
                                           size_t max_size = kDefaultMaxPackageSize);

// Field types; the order matches the alternatives of FieldValue.
enum class FieldType : uint8_t {
  kBool,
  kUint8,
  kInt32,
  kUint32,
  kUint64,
  kDouble,
  kVector3d,
  kVector6d,
  kVector6Int32,
  kVector6Uint32,
};
using Vector6d = std::array<double, 6>;
using FieldValue =
    std::variant<bool, uint8_t, int32_t, uint32_t, uint64_t, double, std::array<double, 3>,
                 Vector6d, std::array<int32_t, 6>, std::array<uint32_t, 6>>;

// "VECTOR6D" → kVector6d. DataLoss for names that are not types (NOT_FOUND / IN_USE are
// handled by ParseSetupReply).
absl::StatusOr<FieldType> ParseFieldType(absl::string_view name);
absl::string_view FieldTypeName(FieldType type);
size_t FieldSize(FieldType type);  // bytes on the wire
inline FieldType TypeOf(const FieldValue& v) { return static_cast<FieldType>(v.index()); }

// A negotiated recipe: the variables of a data package, in order.
struct Recipe {
  uint8_t id = 0;
  std::vector<std::string> names;
  std::vector<FieldType> types;
  size_t ValueBytes() const;                  // payload bytes after the recipe id
  int IndexOf(absl::string_view name) const;  // -1 when absent
};

// Parses the reply to 'O' (outputs = true) or 'I' for the requested `names`: NotFound naming
// every variable the controller reported NOT_FOUND, FailedPrecondition naming IN_USE inputs,
// DataLoss for an empty payload, a type count that differs from names, or an unknown type.
absl::StatusOr<Recipe> ParseSetupReply(absl::string_view payload,
                                       const std::vector<std::string>& names, bool outputs);

// InvalidArgument unless `names` is non-empty, every name non-empty without ',', ' ' or a
// newline, and the comma-joined list at most kMaxVariableListBytes.
absl::Status CheckVariableNames(const std::vector<std::string>& names);

// Recipe id + values. InvalidArgument when the count or a type differs from the recipe.
absl::StatusOr<std::string> EncodeDataPayload(const Recipe& recipe,
                                              const std::vector<FieldValue>& values);
// Decodes the values that follow the recipe id; DataLoss unless exactly ValueBytes() long.
absl::StatusOr<std::vector<FieldValue>> DecodeDataValues(const Recipe& recipe,
                                                         absl::string_view bytes);

struct DataPackage {
  uint8_t recipe_id = 0;
  std::vector<FieldValue> values;  // in recipe order
};

// The value of `name` in a package of `recipe`: NotFound when the recipe lacks it,
// InvalidArgument when it has another type than T.
template <typename T>
absl::StatusOr<T> GetField(const Recipe& recipe, const DataPackage& package,
                           absl::string_view name) {
  const int i = recipe.IndexOf(name);
  if (i < 0 || static_cast<size_t>(i) >= package.values.size()) {
    return absl::NotFoundError(
        absl::StrCat("RTDE variable '", name, "' is not in recipe ", recipe.id));
  }
  const T* value = std::get_if<T>(&package.values[i]);
  if (value == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("RTDE variable '", name, "' has type ", FieldTypeName(recipe.types[i])));
  }
  return *value;
}

struct TextMessage {
  std::string message;
  std::string source;
  uint8_t level = 0;  // 0 exception, 1 error, 2 warning, 3 info
};
absl::StatusOr<TextMessage> DecodeTextMessage(absl::string_view payload);
std::string EncodeTextMessage(const TextMessage& message);  // truncates fields to 255 bytes

struct ControllerVersion {
  uint32_t major = 0, minor = 0, bugfix = 0, build = 0;
};

struct RtdeClientOptions {
  double io_timeout_s = 2.0;  // for a reply, and for the rest of a package once it began
  size_t max_package_size = kDefaultMaxPackageSize;
};

struct Package {
  uint8_t type = 0;
  std::string payload;
};

class RtdeClient {
 public:
  // Connects (no handshake yet).
  static absl::StatusOr<std::unique_ptr<RtdeClient>> Connect(const std::string& host, uint16_t port,
                                                             double timeout_s,
                                                             const RtdeClientOptions& options);
  explicit RtdeClient(TcpSocket socket, const RtdeClientOptions& options = {});

  // The handshake, in this order. FailedPrecondition when the controller refuses.
  absl::Status RequestProtocolVersion(uint16_t version = kProtocolVersion);
  absl::StatusOr<ControllerVersion> GetControllerVersion();
  // `frequency_hz` in (0, 500]; names non-empty, without commas, ≤ 2048 bytes in all.
  absl::StatusOr<Recipe> SetupOutputs(const std::vector<std::string>& names, double frequency_hz);
  absl::StatusOr<Recipe> SetupInputs(const std::vector<std::string>& names);
  absl::Status Start();
  absl::Status Pause();

  // Sends a data package of an input recipe set up by SetupInputs.
  absl::Status SendInputs(const Recipe& recipe, const std::vector<FieldValue>& values);
  // The next data package of an output recipe (text messages are kept, see last_message).
  // DeadlineExceeded when no package begins within timeout_s: the stream stays usable. Every
  // other error leaves the stream unusable (Unavailable: closed; DataLoss: malformed).
  absl::StatusOr<DataPackage> Receive(double timeout_s);

  // Package level (used by the above).
  absl::Status SendPackage(PackageType type, absl::string_view payload);
  absl::StatusOr<Package> ReadPackage(double timeout_s);

  // The latest text message from the controller; empty message when none.
  const TextMessage& last_message() const { return last_message_; }
  const Recipe* output_recipe(uint8_t id) const;
  TcpSocket& socket() { return socket_; }

 private:
  // Sends a request and waits for the reply of the same type, skipping data packages and
  // text messages.
  absl::StatusOr<std::string> Request(PackageType type, absl::string_view payload);
  absl::Status ExpectAccepted(PackageType type, absl::string_view what);

  TcpSocket socket_;
  RtdeClientOptions options_;
  std::map<uint8_t, Recipe> outputs_;
  std::map<uint8_t, Recipe> inputs_;
  TextMessage last_message_;
};

}  // namespace ngf::bridges::rtde

#endif  // NGF_BRIDGES_RTDE_H_
