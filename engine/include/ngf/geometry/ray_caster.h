// Batch ray queries over triangle meshes, backed by Embree 3 (hidden here).
//
// Two objects:
//  - MeshShape: one mesh's BVH in the mesh's own frame. Built once, immutable,
//    shared by any number of scenes (objects of the library are built once and
//    instanced into every simulated scene).
//  - RayScene: a set of posed instances of shapes, each with a user geometry id.
//    Immutable after Build(); all queries are const and thread-safe. To change
//    the geometry build a new RayScene and swap it in (RaySceneHolder).
//
// Distances: a ray is o + t·d with t ∈ [t_near, t_far]; t is in units of |d|
// (with camera rays d has unit z in the camera frame, so t is z-depth).
// Normals: unit geometric normals in the world frame, (v1−v0)×(v2−v0) of the
// hit triangle (they face the side the winding makes "outside").
// Fast paths: camera rays are traced as coherent 8×8 pixel tiles (64-ray
// streams with the COHERENT flag) over TBB; arbitrary ray batches as 64-ray
// streams. The references that trace each ray with rtcIntersect1 in a plain
// loop, and a brute-force intersector, live in the test-support library
// (ngf/reference/ray_casts.h).
//
// Input handling (all queries): t_near < 0 is treated as 0, and when
// !(t_near <= t_far) every ray misses. A ray whose origin or direction is not
// finite, or whose direction is zero, misses (is never handed to Embree).
#ifndef NGF_GEOMETRY_RAY_CASTER_H_
#define NGF_GEOMETRY_RAY_CASTER_H_

#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"
#include "ngf/core/triangle_mesh.h"

namespace ngf::geometry {

inline constexpr uint32_t kInvalidId = std::numeric_limits<uint32_t>::max();

// Structure-of-arrays hit records, one entry per ray.
struct RayHits {
  std::vector<float> t;                // +inf on a miss
  std::vector<uint32_t> primitive_id;  // triangle index in its mesh; kInvalidId on a miss
  std::vector<uint32_t> geometry_id;   // user id of the instance; kInvalidId on a miss
  std::vector<Vec3f> normal;           // unit, world frame; zero on a miss
  std::vector<Vec2f> uv;  // barycentric (u, v) of the hit: p = (1−u−v)v0 + u·v1 + v·v2

  // Sets every array to n entries. Contents are unspecified until a query
  // writes them (every query writes every entry it reports).
  void Resize(size_t n);
  size_t size() const { return t.size(); }
  bool hit(size_t i) const { return geometry_id[i] != kInvalidId; }
};

struct ClosestPoints {
  std::vector<Vec3f> point;     // closest surface point (world)
  std::vector<float> distance;  // +inf when nothing within max_distance
  std::vector<uint32_t> primitive_id;
  std::vector<uint32_t> geometry_id;
  // Sets every array to n entries (contents unspecified until written).
  void Resize(size_t n);
};

class MeshShape {
 public:
  // Builds the BVH (MEDIUM quality, ROBUST traversal). Fails on an invalid or
  // empty mesh, naming the problem.
  static absl::StatusOr<std::shared_ptr<const MeshShape>> Create(
      std::shared_ptr<const TriangleMesh> mesh);
  ~MeshShape();
  MeshShape(const MeshShape&) = delete;
  MeshShape& operator=(const MeshShape&) = delete;

  const TriangleMesh& mesh() const { return *mesh_; }
  const std::shared_ptr<const TriangleMesh>& mesh_ptr() const { return mesh_; }
  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  MeshShape() = default;
  std::shared_ptr<const TriangleMesh> mesh_;
  std::unique_ptr<Impl> impl_;
};

class RayScene {
 public:
  struct Instance {
    std::shared_ptr<const MeshShape> shape;
    SE3 T_W_O;                 // mesh frame → world
    uint32_t geometry_id = 0;  // reported in hits; need not be unique or dense
  };

  // Fails, naming the instance index, on a null shape or a pose that is not
  // finite or not rigid. An empty instance list gives a scene where every
  // query misses.
  static absl::StatusOr<std::shared_ptr<const RayScene>> Build(std::vector<Instance> instances);
  // Convenience: one mesh in the world frame, geometry id 0.
  static absl::StatusOr<std::shared_ptr<const RayScene>> FromMesh(
      std::shared_ptr<const TriangleMesh> mesh);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  const std::vector<Instance>& instances() const { return instances_; }
  size_t num_triangles() const { return num_triangles_; }
  const Bounds3f& bounds() const { return bounds_; }

  // Intersects rays (origins[i], directions[i]) over [t_near, t_far]. Sizes
  // should match; a size mismatch is a caller bug that is handled, not
  // trapped: `hits` is resized to max(origins.size(), directions.size()) and
  // the entries past the shorter span are misses. Fast path: 64-ray streams
  // over TBB (INCOHERENT flag).
  void CastRays(absl::Span<const Vec3f> origins, absl::Span<const Vec3f> directions, RayHits* hits,
                float t_near = 0.0f, float t_far = std::numeric_limits<float>::infinity()) const;

  // Primary rays of a pinhole camera at pose T_W_C, one per pixel centre
  // (integer u, v), row-major: ray index v·width + u. Directions are
  // R_W_C·((u−cx)/fx, (v−cy)/fy, 1), so hits->t is z-depth in metres.
  // Invalid intrinsics (CameraIntrinsics::Validate fails) give an empty
  // `hits`; a non-finite pose gives all misses. The fast path and both per-ray
  // versions (ngf/reference/ray_casts.h) generate bit-identical rays.
  void CastCamera(const CameraIntrinsics& intrinsics, const SE3& T_W_C, RayHits* hits,
                  float t_near = 0.0f, float t_far = std::numeric_limits<float>::infinity()) const;

  // occluded[i] = 1 when anything is hit on [t_near, t_far] (rtcOccluded1M
  // streams). Size mismatch as in CastRays: the extra entries are 0.
  void Occluded(absl::Span<const Vec3f> origins, absl::Span<const Vec3f> directions,
                std::vector<uint8_t>* occluded, float t_near = 0.0f,
                float t_far = std::numeric_limits<float>::infinity()) const;

  // Closest surface point to each query within max_distance (rtcPointQuery).
  // Queries with nothing within max_distance (or a non-finite point) get
  // distance +inf, point zero and kInvalidId ids.
  void ComputeClosestPoints(absl::Span<const Vec3f> points, ClosestPoints* out,
                            float max_distance = std::numeric_limits<float>::infinity()) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }  // internals, for the reference casts

 private:
  RayScene() = default;
  std::vector<Instance> instances_;
  size_t num_triangles_ = 0;
  Bounds3f bounds_;
  std::unique_ptr<Impl> impl_;
};

// Holds the current scene of a changing mesh: readers take a snapshot that stays
// valid while they query; a writer swaps in a new, fully built scene.
class RaySceneHolder {
 public:
  std::shared_ptr<const RayScene> Get() const {
    std::lock_guard<std::mutex> lock(mu_);
    return scene_;
  }
  void Set(std::shared_ptr<const RayScene> scene) {
    std::lock_guard<std::mutex> lock(mu_);
    scene_.swap(scene);
  }

 private:
  mutable std::mutex mu_;
  std::shared_ptr<const RayScene> scene_;
};

// Number of threads ray queries use (TBB default: hardware concurrency).
int RayCasterThreads();

}  // namespace ngf::geometry

#endif  // NGF_GEOMETRY_RAY_CASTER_H_
