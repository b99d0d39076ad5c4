// PLY mesh and point-cloud files (Stanford format), read and written.
//
// Reading accepts `format ascii 1.0` and `format binary_little_endian 1.0`
// with a `vertex` element (x, y, z as float or double; optional nx, ny, nz;
// optional red, green, blue [alpha] as uchar; any other scalar vertex property
// is kept as a float in TriangleMesh::vertex_scalars) and an optional `face`
// element whose `vertex_indices` (or `vertex_index`) list is triangulated as a
// fan. Unknown elements are skipped. Errors name the file, the element and
// the index where reading stopped (e.g. truncated data).
//
// Details: every PLY scalar type (char/uchar/short/ushort/int/uint/float/double
// and the int8/uint8/.../float64 aliases) is accepted for any vertex property;
// list count and index types may be any integer type. Colours may also be
// named diffuse_red/green/blue; integer colours are clamped to 0..255, float
// colours are taken as 0..1; alpha is read and dropped. Faces with fewer than 3
// indices are dropped; an index outside the vertex range is an error. List
// properties of the vertex element are skipped. binary_big_endian is rejected.
//
// Hardening (every reader is a security boundary): the declared element counts
// and list lengths are checked against the bytes present before anything is
// allocated (an element with a count but no properties is refused); vertex
// positions must be finite and within ±kMaxPlyCoordinate (metres), normals
// finite. Errors name the file, the element, the index and the value.
//
// Writing emits x y z [nx ny nz] [red green blue] [extra float properties] and
// triangle faces (uchar count, uint indices). A mesh without faces is a point cloud.
#ifndef NGF_IO_PLY_H_
#define NGF_IO_PLY_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "ngf/core/triangle_mesh.h"

namespace ngf::io {

enum class PlyFormat { kBinaryLittleEndian, kAscii };

// Largest accepted |coordinate| of a vertex, metres.
inline constexpr float kMaxPlyCoordinate = 1e6f;

absl::StatusOr<TriangleMesh> ReadPly(const std::string& path);
// Parses PLY bytes held in memory; `name` stands for the file in errors.
absl::StatusOr<TriangleMesh> ParsePly(std::string_view data, const std::string& name);
absl::Status WritePly(const std::string& path, const TriangleMesh& mesh,
                      PlyFormat format = PlyFormat::kBinaryLittleEndian);
// The bytes WritePly writes (e.g. for a client); `name` stands for the file in errors.
absl::StatusOr<std::string> EncodePly(const TriangleMesh& mesh,
                                      PlyFormat format = PlyFormat::kBinaryLittleEndian,
                                      const std::string& name = "mesh");

}  // namespace ngf::io

#endif  // NGF_IO_PLY_H_
