// Little-endian binary writing and reading of plain values on std streams, for
// ngf's versioned state files (field state, scene state). Values are written
// in host order; the formats are defined as little-endian and a static_assert
// stops a big-endian build.
//
// BinaryReader returns DataLoss naming `context` and what it was reading when
// the stream ends early, e.g. "scene state: stream ended while reading
// keyframe 3 depth". Not thread-safe; one object per stream.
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
  BinaryReader(std::istream& in, std::string context) : in_(in), context_(std::move(context)) {}
  absl::Status Bytes(void* p, size_t n, const std::string& what) {
    in_.read(static_cast<char*>(p), static_cast<std::streamsize>(n));
    if (static_cast<size_t>(in_.gcount()) != n) {
      return absl::DataLossError(absl::StrCat(context_, ": stream ended while reading ", what));
    }
    return absl::OkStatus();
  }
  template <typename T>
  absl::Status Pod(T* v, const std::string& what) {
    static_assert(std::is_trivially_copyable_v<T>);
    return Bytes(v, sizeof(T), what);
  }
  // Reads n values into *v (resized). Refuses n above max_count (a corrupt
  // length must not allocate unbounded memory).
  template <typename T>
  absl::Status Array(std::vector<T>* v, uint64_t n, const std::string& what,
                     uint64_t max_count = uint64_t{1} << 32) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (n > max_count) {
      return absl::DataLossError(
          absl::StrCat(context_, ": ", what, " has ", n, " values, more than ", max_count));
    }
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
    s->resize(n);
    return Bytes(s->data(), n, what);
  }
  const std::string& context() const { return context_; }

 private:
  std::istream& in_;
  std::string context_;
};

}  // namespace ngf::io

#endif  // NGF_IO_BINARY_STREAM_H_
