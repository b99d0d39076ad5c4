#include "ngf/reference/ray_casts.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>

#include "geometry/ray_caster_internal.h"

namespace ngf::reference {

using geometry::RayHits;
using geometry::RayScene;
using namespace ::ngf::geometry::internal;  // NOLINT(build/namespaces)

void CastRaysReference(const RayScene& scene, absl::Span<const Vec3f> origins,
                       absl::Span<const Vec3f> directions, RayHits* hits, float t_near,
                       float t_far) {
  const size_t n = PrepareRays(origins, directions, &t_near, &t_far, hits);
  if (n == 0) return;
  const HitArrays out = ArraysOf(hits);
  ScopedFlushDenormals flush;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (size_t i = 0; i < n; ++i) {
    if (!RayValid(origins[i], directions[i])) {
      StoreMiss(out, i);
      continue;
    }
    RTCRayHit rh;
    InitRayHit(origins[i].data(), directions[i].data(), t_near, t_far, &rh);
    rtcIntersect1(scene.impl().scene, &context, &rh);
    scene.impl().StoreHit(rh, out, i);
  }
}

void CastCameraReference(const RayScene& scene, const CameraIntrinsics& intrinsics,
                         const SE3& T_W_C, RayHits* hits, float t_near, float t_far) {
  CameraRays gen;
  if (!PrepareCamera(intrinsics, T_W_C, &t_near, &t_far, hits, &gen)) return;
  const HitArrays out = ArraysOf(hits);
  ScopedFlushDenormals flush;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (int v = 0; v < gen.height(); ++v) {
    for (int u = 0; u < gen.width(); ++u) {
      RTCRayHit rh;
      gen.Make(u, v, t_near, t_far, &rh);
      rtcIntersect1(scene.impl().scene, &context, &rh);
      scene.impl().StoreHit(rh, out, static_cast<size_t>(v) * gen.width() + u);
    }
  }
}

void CastCameraPerRayParallel(const RayScene& scene, const CameraIntrinsics& intrinsics,
                              const SE3& T_W_C, RayHits* hits, float t_near, float t_far) {
  CameraRays gen;
  if (!PrepareCamera(intrinsics, T_W_C, &t_near, &t_far, hits, &gen)) return;
  const HitArrays out = ArraysOf(hits);
  const RayScene::Impl& impl = scene.impl();
  const int width = gen.width(), height = gen.height();
  const int tiles_x = (width + kTileSize - 1) / kTileSize;
  const int tiles_y = (height + kTileSize - 1) / kTileSize;
  const size_t num_tiles = static_cast<size_t>(tiles_x) * tiles_y;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, num_tiles), [&](const auto& range) {
    ScopedFlushDenormals flush;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (size_t tile = range.begin(); tile != range.end(); ++tile) {
      const Tile t = TileAt(tile, tiles_x, tiles_y, width, height);
      for (int v = t.v0; v < t.v0 + t.h; ++v) {
        for (int u = t.u0; u < t.u0 + t.w; ++u) {
          RTCRayHit rh;
          gen.Make(u, v, t_near, t_far, &rh);
          rtcIntersect1(impl.scene, &context, &rh);
          impl.StoreHit(rh, out, static_cast<size_t>(v) * width + u);
        }
      }
    }
  });
}

bool BruteForceIntersect(const TriangleMesh& mesh, const Vec3f& origin, const Vec3f& direction,
                         float t_near, float t_far, BruteForceHit* hit) {
  // Möller–Trumbore in double precision over every triangle.
  const Vec3d o = origin.cast<double>();
  const Vec3d d = direction.cast<double>();
  double best_t = std::numeric_limits<double>::infinity();
  bool found = false;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& tri = mesh.faces[f];
    const Vec3d v0 = mesh.vertices[tri[0]].cast<double>();
    const Vec3d e1 = mesh.vertices[tri[1]].cast<double>() - v0;
    const Vec3d e2 = mesh.vertices[tri[2]].cast<double>() - v0;
    const Vec3d pvec = d.cross(e2);
    const double det = e1.dot(pvec);
    if (det == 0.0) continue;  // ray parallel to the plane (or degenerate face)
    const double inv_det = 1.0 / det;
    const Vec3d tvec = o - v0;
    const double u = tvec.dot(pvec) * inv_det;
    if (u < 0.0 || u > 1.0) continue;
    const Vec3d qvec = tvec.cross(e1);
    const double v = d.dot(qvec) * inv_det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = e2.dot(qvec) * inv_det;
    if (t < t_near || t > t_far || !(t < best_t)) continue;
    best_t = t;
    found = true;
    if (hit != nullptr) {
      hit->t = static_cast<float>(t);
      hit->primitive_id = static_cast<uint32_t>(f);
      hit->uv = Vec2f(static_cast<float>(u), static_cast<float>(v));
    }
  }
  return found;
}

}  // namespace ngf::reference
