#include "ngf/geometry/mesh_ops.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "ngf/core/status.h"

namespace ngf::geometry {
namespace {

Vec3d V(const TriangleMesh& mesh, uint32_t i) { return mesh.vertices[i].cast<double>(); }

// (v1 − v0) × (v2 − v0) in double precision: twice the area along the normal.
Vec3d FaceCross(const TriangleMesh& mesh, size_t face) {
  const Triangle& f = mesh.faces[face];
  const Vec3d v0 = V(mesh, f[0]);
  return (V(mesh, f[1]) - v0).cross(V(mesh, f[2]) - v0);
}

}  // namespace

TriangleMesh Transformed(const TriangleMesh& mesh, const SE3& T) {
  TriangleMesh out = mesh;
  for (Vec3f& v : out.vertices) v = (T * v.cast<double>()).cast<float>();
  for (Vec3f& n : out.normals) n = T.Rotate(n.cast<double>()).cast<float>();
  return out;
}

Vec3f FaceNormal(const TriangleMesh& mesh, size_t face) {
  const Vec3d c = FaceCross(mesh, face);
  const double len = c.norm();
  if (!(len > 0.0) || !std::isfinite(len)) return Vec3f::Zero();
  return (c / len).cast<float>();
}

void ComputeVertexNormals(TriangleMesh* mesh) {
  std::vector<Vec3d> acc(mesh->vertices.size(), Vec3d::Zero());
  for (size_t f = 0; f < mesh->faces.size(); ++f) {
    // The cross product's length is twice the face area: area weighting.
    const Vec3d c = FaceCross(*mesh, f);
    for (uint32_t i : mesh->faces[f]) acc[i] += c;
  }
  mesh->normals.resize(acc.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    const double len = acc[i].norm();
    mesh->normals[i] = len > 0.0 ? Vec3f((acc[i] / len).cast<float>()) : Vec3f::Zero();
  }
}

TriangleMesh Merge(const std::vector<const TriangleMesh*>& parts) {
  TriangleMesh out;
  bool all_colors = !parts.empty();
  bool all_normals = !parts.empty();
  size_t num_vertices = 0;
  size_t num_faces = 0;
  for (const TriangleMesh* p : parts) {
    all_colors = all_colors && (p->has_colors() || p->vertices.empty());
    all_normals = all_normals && (p->has_normals() || p->vertices.empty());
    num_vertices += p->vertices.size();
    num_faces += p->faces.size();
  }
  // Scalar properties present (by name) in every part, in the first part's order.
  std::vector<std::string> scalar_names;
  if (!parts.empty()) {
    for (const auto& [name, values] : parts.front()->vertex_scalars) {
      bool everywhere = true;
      for (const TriangleMesh* p : parts) everywhere = everywhere && p->FindScalar(name) != nullptr;
      if (everywhere) scalar_names.push_back(name);
    }
  }
  out.vertices.reserve(num_vertices);
  out.faces.reserve(num_faces);
  if (all_colors) out.colors.reserve(num_vertices);
  if (all_normals) out.normals.reserve(num_vertices);
  for (const std::string& name : scalar_names) {
    out.vertex_scalars.emplace_back(name, std::vector<float>());
    out.vertex_scalars.back().second.reserve(num_vertices);
  }
  for (const TriangleMesh* p : parts) {
    const uint32_t offset = static_cast<uint32_t>(out.vertices.size());
    out.vertices.insert(out.vertices.end(), p->vertices.begin(), p->vertices.end());
    for (const Triangle& f : p->faces) {
      out.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
    }
    if (all_colors) out.colors.insert(out.colors.end(), p->colors.begin(), p->colors.end());
    if (all_normals) out.normals.insert(out.normals.end(), p->normals.begin(), p->normals.end());
    for (auto& [name, values] : out.vertex_scalars) {
      const std::vector<float>* src = p->FindScalar(name);
      values.insert(values.end(), src->begin(), src->end());
    }
  }
  return out;
}

absl::Status CheckObjectMesh(const TriangleMesh& mesh, double min_extent_m, double max_extent_m) {
  if (mesh.faces.empty()) return InvalidArgument("mesh has no faces");
  size_t with_area = 0;
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    with_area += FaceCross(mesh, i).norm() > 1e-14;  // twice the area, m^2
  }
  if (2 * with_area < mesh.faces.size()) {
    return InvalidArgument("mesh is degenerate: ", mesh.faces.size() - with_area, " of ",
                           mesh.faces.size(), " faces have no area");
  }
  const Vec3f size = mesh.Bounds().Size();
  for (int k = 0; k < 3; ++k) {
    if (!(size[k] >= min_extent_m && size[k] <= max_extent_m)) {
      return InvalidArgument("mesh extent (", size.x(), ", ", size.y(), ", ", size.z(),
                             ") m is outside [", min_extent_m, ", ", max_extent_m, "] m on axis ",
                             k);
    }
  }
  return absl::OkStatus();
}

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0.0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) area += 0.5 * FaceCross(mesh, f).norm();
  return area;
}

double EnclosedVolume(const TriangleMesh& mesh, Vec3d* centroid) {
  // Signed tetrahedra from a reference point inside the bounds (reduces
  // cancellation for meshes far from the origin) to every face.
  const Bounds3f b = mesh.Bounds();
  const Vec3d ref = b.IsEmpty() ? Vec3d::Zero() : Vec3d(b.Center().cast<double>());
  double volume = 0.0;
  Vec3d moment = Vec3d::Zero();
  for (const Triangle& f : mesh.faces) {
    const Vec3d a = V(mesh, f[0]) - ref;
    const Vec3d c1 = V(mesh, f[1]) - ref;
    const Vec3d c2 = V(mesh, f[2]) - ref;
    const double vol = a.dot(c1.cross(c2)) / 6.0;
    volume += vol;
    moment += vol * (a + c1 + c2) / 4.0;  // tetra centroid (ref + a + c1 + c2)/4 − ref
  }
  if (centroid != nullptr) {
    *centroid = volume != 0.0 ? Vec3d(ref + moment / volume) : ref;
  }
  return volume;
}

std::vector<SurfaceSample> SampleSurface(const TriangleMesh& mesh, size_t n, Rng* rng) {
  std::vector<SurfaceSample> out;
  if (n == 0 || mesh.faces.empty()) return out;
  std::vector<double> cdf(mesh.faces.size());
  double total = 0.0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    total += 0.5 * FaceCross(mesh, f).norm();
    cdf[f] = total;
  }
  if (!(total > 0.0) || !std::isfinite(total)) return out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const double x = rng->Uniform() * total;
    size_t f = static_cast<size_t>(std::upper_bound(cdf.begin(), cdf.end(), x) - cdf.begin());
    if (f >= cdf.size()) f = cdf.size() - 1;
    // Uniform barycentric coordinates (square-root parametrisation).
    const double r1 = std::sqrt(rng->Uniform());
    const double r2 = rng->Uniform();
    const double b0 = 1.0 - r1;
    const double b1 = r1 * (1.0 - r2);
    const double b2 = r1 * r2;
    const Triangle& t = mesh.faces[f];
    const Vec3d p = b0 * V(mesh, t[0]) + b1 * V(mesh, t[1]) + b2 * V(mesh, t[2]);
    out.push_back({p.cast<float>(), FaceNormal(mesh, f), static_cast<uint32_t>(f)});
  }
  return out;
}

TriangleMesh MakeBox(const Vec3f& min, const Vec3f& max) {
  TriangleMesh m;
  // Vertex i has x from bit 0, y from bit 1, z from bit 2 (0 = min, 1 = max).
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? max.x() : min.x(), (i & 2) ? max.y() : min.y(),
                            (i & 4) ? max.z() : min.z());
  }
  // Two triangles per face, counter-clockwise seen from outside.
  m.faces = {
      {0, 4, 6}, {0, 6, 2},  // −x
      {1, 3, 7}, {1, 7, 5},  // +x
      {0, 1, 5}, {0, 5, 4},  // −y
      {2, 6, 7}, {2, 7, 3},  // +y
      {0, 2, 3}, {0, 3, 1},  // −z
      {4, 5, 7}, {4, 7, 6},  // +z
  };
  return m;
}

TriangleMesh MakeSphere(const Vec3f& center, float radius, int rings, int segments) {
  rings = std::max(rings, 2);
  segments = std::max(segments, 3);
  TriangleMesh m;
  m.vertices.reserve(2 + static_cast<size_t>(rings - 1) * segments);
  m.faces.reserve(2 * static_cast<size_t>(rings - 1) * segments);
  const Vec3d c = center.cast<double>();
  const double r = radius;
  m.vertices.push_back((c + Vec3d(0, 0, r)).cast<float>());  // north pole, index 0
  for (int i = 1; i < rings; ++i) {
    const double theta = std::numbers::pi * i / rings;  // polar angle from +z
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * std::numbers::pi * j / segments;
      const Vec3d d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                    std::cos(theta));
      m.vertices.push_back((c + r * d).cast<float>());
    }
  }
  const uint32_t south = static_cast<uint32_t>(m.vertices.size());
  m.vertices.push_back((c + Vec3d(0, 0, -r)).cast<float>());
  auto ring_vertex = [segments](int ring, int seg) {
    return static_cast<uint32_t>(1 + (ring - 1) * segments + (seg % segments));
  };
  // With θ growing downwards and φ counter-clockwise about +z, the
  // (θ, φ) parameter frame is right-handed with the outward normal.
  for (int j = 0; j < segments; ++j)
    m.faces.push_back({0, ring_vertex(1, j), ring_vertex(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      const uint32_t a = ring_vertex(i, j), b = ring_vertex(i, j + 1);
      const uint32_t c0 = ring_vertex(i + 1, j), d = ring_vertex(i + 1, j + 1);
      m.faces.push_back({a, c0, d});
      m.faces.push_back({a, d, b});
    }
  }
  for (int j = 0; j < segments; ++j) {
    m.faces.push_back({ring_vertex(rings - 1, j), south, ring_vertex(rings - 1, j + 1)});
  }
  return m;
}

}  // namespace ngf::geometry
