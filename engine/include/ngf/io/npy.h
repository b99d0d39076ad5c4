// NumPy .npy files (format versions 1.0–3.0 read, 1.0 written), C order only.
// Supported dtypes: float32 '<f4', float64 '<f8', int32 '<i4', int64 '<i8'
// (no typed writer), uint8 '|u1', bool '|b1'. Fortran-order or big-endian files are
// rejected with an error naming the file and the header field (fortran_order
// True is accepted only when at most one extent is > 1, where both orders
// coincide). Truncated data is an error (bytes expected vs found); bytes after
// the data are ignored. Writing produces exactly numpy's version-1.0 bytes
// (numpy ≥ 1.24 header text, padded with spaces to a multiple of 64 bytes
// including the final newline); WriteNpy(NpyArray) writes any dtype, int64 too.
#ifndef NGF_IO_NPY_H_
#define NGF_IO_NPY_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace ngf::io {

enum class NpyDtype { kFloat32, kFloat64, kInt32, kInt64, kUint8, kBool };
const char* NpyDtypeName(NpyDtype dtype);  // "float32", ...

struct NpyArray {
  NpyDtype dtype = NpyDtype::kFloat64;
  std::vector<size_t> shape;   // empty = scalar
  std::vector<uint8_t> bytes;  // little-endian, C order

  size_t num_elements() const;
  // Converts every element to double (any dtype).
  std::vector<double> ToDouble() const;
  // Checks dtype and shape: a -1 in `expected_shape` matches any extent.
  // The error names `what` (usually the file), the expected and the found value.
  absl::Status Expect(NpyDtype expected_dtype, const std::vector<int64_t>& expected_shape,
                      const std::string& what) const;
  // Checks only the shape (any dtype), same error style.
  absl::Status ExpectShape(const std::vector<int64_t>& expected_shape,
                           const std::string& what) const;
};

// Reading checks the declared shape against the bytes present before copying
// (a product that overflows, more than 64 extents or missing bytes are errors).
absl::StatusOr<NpyArray> ReadNpy(const std::string& path);
// Parses .npy bytes held in memory; `name` stands for the file in errors.
absl::StatusOr<NpyArray> ParseNpy(std::string_view data, const std::string& name);

// The header of .npy bytes, checked as ParseNpy checks it (the data is all there), for a reader
// that converts the data in place instead of copying it (a large grasp file).
struct NpyHeader {
  NpyDtype dtype = NpyDtype::kFloat64;
  std::vector<size_t> shape;
  size_t data_offset = 0;  // where the elements start in the bytes
  size_t data_bytes = 0;   // product of the shape × the item size
};
absl::StatusOr<NpyHeader> ParseNpyHeader(std::string_view data, const std::string& name);
// The shape check of NpyArray::ExpectShape for any shape.
absl::Status ExpectNpyShape(const std::vector<size_t>& shape,
                            const std::vector<int64_t>& expected_shape, const std::string& what);
absl::Status WriteNpy(const std::string& path, const NpyArray& array);

// Typed writers: `data` holds the elements in C order; its size must equal the
// product of `shape`.
absl::Status WriteNpy(const std::string& path, absl::Span<const float> data,
                      const std::vector<size_t>& shape);
absl::Status WriteNpy(const std::string& path, absl::Span<const double> data,
                      const std::vector<size_t>& shape);
absl::Status WriteNpy(const std::string& path, absl::Span<const int32_t> data,
                      const std::vector<size_t>& shape);
absl::Status WriteNpy(const std::string& path, absl::Span<const uint8_t> data,
                      const std::vector<size_t>& shape, bool as_bool = false);

}  // namespace ngf::io

#endif  // NGF_IO_NPY_H_
