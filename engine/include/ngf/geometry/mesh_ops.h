// Algorithms on TriangleMesh: transforms, normals, merging, areas,
// area-uniform surface sampling, and the plausibility check of object meshes.
#ifndef NGF_GEOMETRY_MESH_OPS_H_
#define NGF_GEOMETRY_MESH_OPS_H_

#include <vector>

#include "absl/status/status.h"
#include "ngf/core/random.h"
#include "ngf/core/se3.h"
#include "ngf/core/triangle_mesh.h"

namespace ngf::geometry {

// Applies T to vertices and rotates normals.
TriangleMesh Transformed(const TriangleMesh& mesh, const SE3& T);
// Unit face normal (zero for degenerate faces).
Vec3f FaceNormal(const TriangleMesh& mesh, size_t face);
// Area-weighted vertex normals, replacing mesh->normals.
void ComputeVertexNormals(TriangleMesh* mesh);
// Concatenates meshes (attributes kept only when every part has them).
TriangleMesh Merge(const std::vector<const TriangleMesh*>& parts);
double SurfaceArea(const TriangleMesh& mesh);
// Volume enclosed by a closed, outward-oriented mesh (divergence theorem) and
// its centroid (centre of mass at uniform density).
double EnclosedVolume(const TriangleMesh& mesh, Vec3d* centroid = nullptr);

// The graspable-object mesh check of every mesh reader (object library, GraspNet models): the
// mesh has faces, at least half of them have area (a mesh of coincident vertices or faces
// (0,0,0) is refused), and its extent on every axis is in [min_extent_m, max_extent_m].
// InvalidArgument naming the counts or the extent.
absl::Status CheckObjectMesh(const TriangleMesh& mesh, double min_extent_m = 1e-3,
                             double max_extent_m = 2.0);

struct SurfaceSample {
  Vec3f point;
  Vec3f normal;  // unit face normal
  uint32_t face;
};
// `n` points uniformly distributed over the surface area.
std::vector<SurfaceSample> SampleSurface(const TriangleMesh& mesh, size_t n, Rng* rng);

// An axis-aligned box mesh (12 outward-facing triangles).
TriangleMesh MakeBox(const Vec3f& min, const Vec3f& max);
// A UV sphere with `rings` × `segments` quads, outward-facing.
TriangleMesh MakeSphere(const Vec3f& center, float radius, int rings = 32, int segments = 64);

}  // namespace ngf::geometry

#endif  // NGF_GEOMETRY_MESH_OPS_H_
