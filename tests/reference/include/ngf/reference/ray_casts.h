// Reference ray queries for testing and benchmarking the Embree ray caster
// (ngf/geometry/ray_caster.h): each ray traced alone with rtcIntersect1 in a plain loop, and a
// brute-force Möller–Trumbore intersector for tiny meshes. Same input handling and hit records
// as the fast paths (the camera versions generate bit-identical rays). Test-support library
// ngf_reference, not part of the engine.
#ifndef NGF_REFERENCE_RAY_CASTS_H_
#define NGF_REFERENCE_RAY_CASTS_H_

#include <limits>

#include "absl/types/span.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"
#include "ngf/geometry/ray_caster.h"

namespace ngf::reference {

// RayScene::CastRays, one ray at a time on this thread.
void CastRaysReference(const geometry::RayScene& scene, absl::Span<const Vec3f> origins,
                       absl::Span<const Vec3f> directions, geometry::RayHits* hits,
                       float t_near = 0.0f, float t_far = std::numeric_limits<float>::infinity());

// RayScene::CastCamera, one ray at a time on this thread, row-major.
void CastCameraReference(const geometry::RayScene& scene, const CameraIntrinsics& intrinsics,
                         const SE3& T_W_C, geometry::RayHits* hits, float t_near = 0.0f,
                         float t_far = std::numeric_limits<float>::infinity());

// The per-ray baseline for benchmarks: the same 8×8 tiles over TBB as CastCamera, but each ray
// traced alone with rtcIntersect1 (no stream, no coherent traversal). Same results as
// CastCameraReference.
void CastCameraPerRayParallel(const geometry::RayScene& scene, const CameraIntrinsics& intrinsics,
                              const SE3& T_W_C, geometry::RayHits* hits, float t_near = 0.0f,
                              float t_far = std::numeric_limits<float>::infinity());

// Brute force over every triangle of a (tiny) mesh, in double: the nearest hit with t in
// [t_near, t_far], or false.
struct BruteForceHit {
  float t;
  uint32_t primitive_id;
  Vec2f uv;
};
bool BruteForceIntersect(const TriangleMesh& mesh, const Vec3f& origin, const Vec3f& direction,
                         float t_near, float t_far, BruteForceHit* hit);

}  // namespace ngf::reference

#endif  // NGF_REFERENCE_RAY_CASTS_H_
