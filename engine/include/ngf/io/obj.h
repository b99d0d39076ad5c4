// Wavefront OBJ meshes (positions and faces only), read and written: the
// `textured.obj` of GraspNet-1Billion models that dex-net's ObjFile reads.
//
// Reading: `v x y z [w]` lines give vertices (w ignored); `f` lines give
// faces whose entries are `i`, `i/t`, `i//n` or `i/t/n` (only i is used;
// 1-based, negative = relative to the last vertex so far), triangulated as a
// fan; faces with fewer than 3 entries are dropped. Every other line (`vt`,
// `vn`, `o`, `g`, `s`, `usemtl`, `mtllib`, comments) is skipped. Vertices
// must be finite and within ±kMaxObjCoordinate; an index outside the
// vertices defined so far is an error. Errors name the file, the line and
// the value.
//
// Writing: `v x y z` with 9 significant digits (float positions round-trip
// exactly) and `f a b c` (1-based), atomically. Colours and normals are not
// written.
#ifndef NGF_IO_OBJ_H_
#define NGF_IO_OBJ_H_

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/core/triangle_mesh.h"

namespace ngf::io {

inline constexpr float kMaxObjCoordinate = 1e6f;

absl::StatusOr<TriangleMesh> ReadObj(const std::string& path);
// Parses OBJ text held in memory; `name` stands for the file in errors.
absl::StatusOr<TriangleMesh> ParseObj(std::string_view text, const std::string& name);
absl::Status WriteObj(const std::string& path, const TriangleMesh& mesh);

}  // namespace ngf::io

#endif  // NGF_IO_OBJ_H_
