// The triangle-mesh container shared by io (PLY), geometry (ray casting,
// marching cubes, sampling) and sim. It is plain data in core, like Image, so
// that io can read and write it without depending on geometry; the algorithms
// on meshes live in ngf/geometry/mesh_ops.h.
//
// Vertices are in metres in the mesh's own frame (object frame O for library
// objects, world frame W for extracted scene meshes). Faces index vertices
// counter-clockwise seen from outside, so the geometric normal
// (v1 − v0) × (v2 − v0) points out of the surface.
#ifndef NGF_CORE_TRIANGLE_MESH_H_
#define NGF_CORE_TRIANGLE_MESH_H_

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "ngf/core/bounds.h"
#include "ngf/core/types.h"

namespace ngf {

using Triangle = std::array<uint32_t, 3>;

struct TriangleMesh {
  std::vector<Vec3f> vertices;
  std::vector<Triangle> faces;
  // Optional per-vertex attributes: each is empty or has vertices.size() entries.
  std::vector<Rgb8> colors;
  std::vector<Vec3f> normals;
  // Extra named per-vertex float properties (e.g. "graspness"), each with
  // vertices.size() values. Written to and read from PLY as float vertex properties.
  std::vector<std::pair<std::string, std::vector<float>>> vertex_scalars;

  size_t num_vertices() const { return vertices.size(); }
  size_t num_faces() const { return faces.size(); }
  bool has_colors() const { return !colors.empty(); }
  bool has_normals() const { return !normals.empty(); }
  // Returns the named scalar property or nullptr.
  const std::vector<float>* FindScalar(std::string_view name) const;

  // OK when attribute sizes match, all face indices are in range, and all
  // vertex coordinates are finite. The error names the first offending element.
  absl::Status Validate() const;
  Bounds3f Bounds() const;
};

}  // namespace ngf

#endif  // NGF_CORE_TRIANGLE_MESH_H_
