#include "ngf/core/triangle_mesh.h"

#include <cmath>

#include "ngf/core/status.h"

namespace ngf {

const std::vector<float>* TriangleMesh::FindScalar(std::string_view name) const {
  for (const auto& [n, v] : vertex_scalars) {
    if (n == name) return &v;
  }
  return nullptr;
}

absl::Status TriangleMesh::Validate() const {
  const size_t n = vertices.size();
  if (!colors.empty() && colors.size() != n) {
    return InvalidArgument("mesh has ", colors.size(), " colours for ", n, " vertices");
  }
  if (!normals.empty() && normals.size() != n) {
    return InvalidArgument("mesh has ", normals.size(), " normals for ", n, " vertices");
  }
  for (const auto& [name, values] : vertex_scalars) {
    if (values.size() != n) {
      return InvalidArgument("mesh vertex property '", name, "' has ", values.size(),
                             " values for ", n, " vertices");
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (!vertices[i].allFinite()) return InvalidArgument("mesh vertex ", i, " is not finite");
  }
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces[f][k] >= n) {
        return InvalidArgument("mesh face ", f, " index ", faces[f][k], " out of range (", n,
                               " vertices)");
      }
    }
  }
  return absl::OkStatus();
}

Bounds3f TriangleMesh::Bounds() const {
  Bounds3f b;
  for (const Vec3f& v : vertices) b.Extend(v);
  return b;
}

}  // namespace ngf
