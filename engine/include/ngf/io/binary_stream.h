// Little-endian binary writing and reading of plain values on std streams, for
// ngf's versioned state files (field state, scene state). Values are written
// in host order; the formats are defined as little-endian and a static_assert
// stops a big-endian build.
//
// BinaryReader returns DataLoss naming `context` and what it was reading when
// the stream ends early, e.g. "scene state: stream ended while reading
// keyframe 3 depth", or, when it knows the bytes left (a file's size), before
// allocating for a length that the file cannot hold. Not thread-safe; one
// object per stream.
#ifndef NGF_IO_BINARY_STREAM_H_
#define NGF_IO_BINARY_STREAM_H_

#include <bit>
#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/types/span.h"

namespace ngf::io {

static_assert(std::endian::native == std::endian::little,
              "ngf state files are little-endian; add byte swapping for this host");
static_assert(sizeof(bool) == 1, "a stored bool is one byte");

class BinaryWriter {
 public:
  explicit BinaryWriter(std::ostream& out) : out_(out) {}
  void Bytes(const void* p, size_t n) { out_.write(static_cast<const char*>(p), n); }
  template <typename T>
  void Pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    Bytes(&v, sizeof(T));
  }
  template <typename T>
  void Array(absl::Span<const T> v) {
    static_assert(std::is_trivially_copyable_v<T>);
    Bytes(v.data(), v.size() * sizeof(T));
  }
  void Floats(absl::Span<const float> v) { Array(v); }
  // u64 length, then the bytes.
  void String(const std::string& s) {
    Pod<uint64_t>(s.size());
    Bytes(s.data(), s.size());
  }
  bool ok() const { return static_cast<bool>(out_); }

 private:
  std::ostream& out_;
};

class BinaryReader {
 public:
  // `available`: the bytes left in the stream when known (a file's size), so that a length read
  // from the data is checked against what is there before anything is allocated for it.
  BinaryReader(std::istream& in, std::string context, uint64_t available = kUnknown)
      : in_(in), context_(std::move(context)), available_(available) {}
  static constexpr uint64_t kUnknown = ~uint64_t{0};

  absl::Status Bytes(void* p, size_t n, const std::string& what) {
    if (absl::Status st = Need(n, what); !st.ok()) return st;
    in_.read(static_cast<char*>(p), static_cast<std::streamsize>(n));
    if (static_cast<size_t>(in_.gcount()) != n) {
      return absl::DataLossError(absl::StrCat(context_, ": stream ended while reading ", what));
    }
    consumed_ += n;
    return absl::OkStatus();
  }
  // A plain value. A bool is one byte that must be 0 or 1 (any other byte is not a bool: copying
  // it into one would be undefined behaviour); enums are read through their underlying type by
  // the caller, which checks the range.
  template <typename T>
  absl::Status Pod(T* v, const std::string& what) {
    static_assert(std::is_trivially_copyable_v<T> && !std::is_enum_v<T>);
    if constexpr (std::is_same_v<T, bool>) {
      uint8_t byte = 0;
      if (absl::Status st = Bytes(&byte, 1, what); !st.ok()) return st;
      if (byte > 1) {
        return absl::DataLossError(absl::StrCat(context_, ": ", what, " is byte ",
                                                static_cast<int>(byte), ", not a bool (0 or 1)"));
      }
      *v = byte == 1;
      return absl::OkStatus();
    } else {
      return Bytes(v, sizeof(T), what);
    }
  }
  // DataLoss unless `n` more bytes are known to be there (always OK when the size is unknown).
  absl::Status Need(uint64_t n, const std::string& what) const {
    if (available_ == kUnknown || n <= remaining()) return absl::OkStatus();
    return absl::DataLossError(absl::StrCat(context_, ": ", what, " needs ", n,
                                            " bytes, the file has ", remaining(), " left"));
  }
  uint64_t remaining() const { return available_ == kUnknown ? kUnknown : available_ - consumed_; }
  // Reads n values into *v (resized). Refuses n above max_count or beyond the bytes present (a
  // corrupt length must not allocate unbounded memory).
  template <typename T>
  absl::Status Array(std::vector<T>* v, uint64_t n, const std::string& what,
                     uint64_t max_count = uint64_t{1} << 32) {
    static_assert(std::is_trivially_copyable_v<T> && !std::is_same_v<T, bool> &&
                  !std::is_enum_v<T>);
    if (n > max_count) {
      return absl::DataLossError(
          absl::StrCat(context_, ": ", what, " has ", n, " values, more than ", max_count));
    }
    if (absl::Status st = Need(n * sizeof(T), what); !st.ok()) return st;
    v->resize(n);
    return Bytes(v->data(), n * sizeof(T), what);
  }
  absl::Status Floats(std::vector<float>* v, size_t n, const std::string& what) {
    return Array(v, n, what);
  }
  absl::Status String(std::string* s, const std::string& what, uint64_t max_size = 1 << 20) {
    uint64_t n = 0;
    if (absl::Status st = Pod(&n, what + " length"); !st.ok()) return st;
    if (n > max_size) {
      return absl::DataLossError(
          absl::StrCat(context_, ": ", what, " length ", n, " exceeds ", max_size));
    }
    if (absl::Status st = Need(n, what); !st.ok()) return st;
    s->resize(n);
    return Bytes(s->data(), n, what);
  }
  const std::string& context() const { return context_; }

 private:
  std::istream& in_;
  std::string context_;
  uint64_t available_;
  uint64_t consumed_ = 0;
};

}  // namespace ngf::io

#endif  // NGF_IO_BINARY_STREAM_H_
