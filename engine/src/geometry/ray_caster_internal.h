// Internals of the Embree ray caster (ray_caster.cc) shared with the reference casts of the
// test-support library (tests/reference: ngf::reference::CastRaysReference …): the private
// state of MeshShape and RayScene, ray and hit records, camera-ray generation and tiling. Not a
// public header; includes Embree.
#ifndef NGF_SRC_GEOMETRY_RAY_CASTER_INTERNAL_H_
#define NGF_SRC_GEOMETRY_RAY_CASTER_INTERNAL_H_

#include <embree3/rtcore.h>
#include <emmintrin.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"
#include "ngf/geometry/ray_caster.h"

namespace ngf::geometry {
namespace internal {

inline constexpr int kTileSize = 8;                        // camera tiles are 8×8 pixels
inline constexpr int kStreamSize = kTileSize * kTileSize;  // rays per rtcIntersect1M call
inline constexpr float kInf = std::numeric_limits<float>::infinity();

// Sets flush-to-zero and denormals-are-zero (Embree's recommendation for
// tracing threads) for the scope, restoring the caller's MXCSR afterwards so
// that other work on the same TBB worker is unaffected.
class ScopedFlushDenormals {
 public:
  ScopedFlushDenormals() : saved_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~ScopedFlushDenormals() { _mm_setcsr(saved_); }
  ScopedFlushDenormals(const ScopedFlushDenormals&) = delete;
  ScopedFlushDenormals& operator=(const ScopedFlushDenormals&) = delete;

 private:
  unsigned int saved_;
};

// ---------------------------------------------------------------------------
// Rays and hits.

inline bool RayValid(const Vec3f& o, const Vec3f& d) {
  return o.allFinite() && d.allFinite() && (d.x() != 0.0f || d.y() != 0.0f || d.z() != 0.0f);
}

// Normalises [t_near, t_far]; false when the interval is empty or NaN.
inline bool NormalizeRange(float* t_near, float* t_far) {
  if (!(*t_near <= *t_far)) return false;
  *t_near = std::max(*t_near, 0.0f);
  return *t_near <= *t_far;
}

// Fills a ray with three 16-byte stores (org+tnear, dir+time,
// tfar+mask+id+flags): Embree loads these groups as single 16-byte vectors,
// and a vector load of several separate scalar stores cannot be
// store-forwarded (Embree's performance recommendations).
inline void InitRay(const float o[3], const float d[3], float t_near, float t_far, RTCRay* r) {
  static_assert(offsetof(RTCRay, tnear) == 12 && offsetof(RTCRay, time) == 28 &&
                offsetof(RTCRay, flags) == 44 && alignof(RTCRay) >= 16);
  float* f = &r->org_x;
  _mm_store_ps(f, _mm_setr_ps(o[0], o[1], o[2], t_near));
  _mm_store_ps(f + 4, _mm_setr_ps(d[0], d[1], d[2], 0.0f));
  // tfar, mask = all ones, id = 0, flags = 0.
  _mm_store_ps(f + 8, _mm_castsi128_ps(_mm_setr_epi32(std::bit_cast<int32_t>(t_far), -1, 0, 0)));
}

inline void InitRayHit(const float o[3], const float d[3], float t_near, float t_far,
                       RTCRayHit* rh) {
  InitRay(o, d, t_near, t_far, &rh->ray);
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

// Raw pointers into a RayHits, for the inner loops.
struct HitArrays {
  float* t;
  uint32_t* primitive_id;
  uint32_t* geometry_id;
  Vec3f* normal;
  Vec2f* uv;
};

inline HitArrays ArraysOf(RayHits* hits) {
  return {hits->t.data(), hits->primitive_id.data(), hits->geometry_id.data(), hits->normal.data(),
          hits->uv.data()};
}

inline void StoreMiss(const HitArrays& out, size_t i) {
  out.t[i] = kInf;
  out.primitive_id[i] = kInvalidId;
  out.geometry_id[i] = kInvalidId;
  out.normal[i].setZero();
  out.uv[i].setZero();
}

inline void StoreMisses(const HitArrays& out, size_t begin, size_t end) {
  for (size_t i = begin; i < end; ++i) StoreMiss(out, i);
}

// Per-instance data the hit and closest-point code needs.
struct InstanceData {
  Mat3f R_W_O = Mat3f::Identity();
  Mat3f R_O_W = Mat3f::Identity();
  Vec3f t_W_O = Vec3f::Zero();
  bool identity = true;
  uint32_t geometry_id = 0;
  const float* vertices = nullptr;  // MeshShape::Impl::vertices (padded xyz)
  const Triangle* faces = nullptr;
};

// Ray generation shared by every camera path, so all of them trace bit-identical
// rays: direction(u, v) = float(column[u] + row[v]) with the per-column and
// per-row terms of R_W_C·((u−cx)/fx, (v−cy)/fy, 1) computed once per call (in
// double, by this one piece of code). The per-ray work is a single double add
// per component, which cannot be contracted into an FMA, so the result does
// not depend on inlining or vectorisation of the caller.
class CameraRays {
 public:
  // False when the intrinsics or the pose are unusable.
  bool Init(const CameraIntrinsics& in, const SE3& T_W_C) {
    if (!in.Validate().ok()) return false;
    width_ = in.width;
    height_ = in.height;
    if (!T_W_C.R().allFinite() || !T_W_C.t().allFinite()) return false;
    const Mat3d& R = T_W_C.R();
    column_.resize(static_cast<size_t>(width_));
    row_.resize(static_cast<size_t>(height_));
    for (int u = 0; u < width_; ++u) column_[u] = R.col(0) * ((u - in.cx) / in.fx);
    for (int v = 0; v < height_; ++v) row_[v] = R.col(1) * ((v - in.cy) / in.fy) + R.col(2);
    for (int k = 0; k < 3; ++k) origin_[k] = static_cast<float>(T_W_C.t()(k));
    return true;
  }
  int width() const { return width_; }
  int height() const { return height_; }

  void Make(int u, int v, float t_near, float t_far, RTCRayHit* rh) const {
    const Vec3d d = column_[u] + row_[v];
    const float dir[3] = {static_cast<float>(d.x()), static_cast<float>(d.y()),
                          static_cast<float>(d.z())};
    InitRayHit(origin_, dir, t_near, t_far, rh);
  }

 private:
  int width_ = 0;
  int height_ = 0;
  float origin_[3] = {0, 0, 0};
  std::vector<Vec3d> column_;
  std::vector<Vec3d> row_;
};

// Pixel rectangle of the tile with linear index `tile`. Tiles are visited in
// blocks of kTileGroup×kTileGroup tiles (64×64 pixels), row-major within a
// block and blocks row-major, so that consecutive tiles (and TBB's contiguous
// sub-ranges) cover compact image regions whose BVH nodes stay in cache
// (measured ~10% faster than plain row-major tiles at 1280x720).
inline constexpr int kTileGroup = 8;
struct Tile {
  int u0, v0, w, h;
};
inline Tile TileAt(size_t tile, int tiles_x, int tiles_y, int width, int height) {
  const size_t group_row_tiles = static_cast<size_t>(kTileGroup) * tiles_x;
  const int gr = static_cast<int>(tile / group_row_tiles);
  const int hg = std::min(kTileGroup, tiles_y - gr * kTileGroup);  // tile rows in this block row
  const size_t in_row = tile - gr * group_row_tiles;
  const int full_groups = tiles_x / kTileGroup;
  const int gc = std::min(static_cast<int>(in_row / (kTileGroup * hg)), full_groups);
  const int local = static_cast<int>(in_row - static_cast<size_t>(gc) * kTileGroup * hg);
  const int wg = std::min(kTileGroup, tiles_x - gc * kTileGroup);  // tile columns in this block
  const int tx = gc * kTileGroup + local % wg;
  const int ty = gr * kTileGroup + local / wg;
  Tile t{tx * kTileSize, ty * kTileSize, 0, 0};
  t.w = std::min(kTileSize, width - t.u0);
  t.h = std::min(kTileSize, height - t.v0);
  return t;
}

// Shared front matter of the camera paths: sizes `hits`; false when there is
// nothing to trace (all entries already written as misses).
inline bool PrepareCamera(const CameraIntrinsics& intrinsics, const SE3& T_W_C, float* t_near,
                          float* t_far, RayHits* hits, CameraRays* rays) {
  if (!intrinsics.Validate().ok()) {
    hits->Resize(0);
    return false;
  }
  hits->Resize(static_cast<size_t>(intrinsics.width) * intrinsics.height);
  if (!rays->Init(intrinsics, T_W_C) || !NormalizeRange(t_near, t_far)) {
    StoreMisses(ArraysOf(hits), 0, hits->size());
    return false;
  }
  return true;
}

// Shared front matter of the ray-batch paths: sizes `hits` to max(origins, directions), writes
// misses past the shorter span, normalises the range; returns the number of rays to trace (0
// when the range is empty: then every entry is a miss already).
inline size_t PrepareRays(absl::Span<const Vec3f> origins, absl::Span<const Vec3f> directions,
                          float* t_near, float* t_far, RayHits* hits) {
  const size_t n = std::min(origins.size(), directions.size());
  const size_t n_out = std::max(origins.size(), directions.size());
  hits->Resize(n_out);
  const HitArrays out = ArraysOf(hits);
  StoreMisses(out, n, n_out);
  if (!NormalizeRange(t_near, t_far)) {
    StoreMisses(out, 0, n);
    return 0;
  }
  return n;
}

}  // namespace internal

struct MeshShape::Impl {
  RTCScene scene = nullptr;
  // x, y, z per vertex plus one float of padding: Embree reads every vertex
  // with 16-byte loads, so a shared FLOAT3 vertex buffer must be padded.
  std::vector<float> vertices;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }
};

struct RayScene::Impl {
  // The top-level scene of instances, or (one instance at the identity pose)
  // that shape's own scene; then Embree reports no instance id and hits
  // belong to instance 0.
  RTCScene scene = nullptr;
  std::vector<internal::InstanceData> instances;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }

  // Writes the hit (or miss) of `rh` to entry i.
  void StoreHit(const RTCRayHit& rh, const internal::HitArrays& out, size_t i) const {
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
      internal::StoreMiss(out, i);
      return;
    }
    const uint32_t inst = rh.hit.instID[0] == RTC_INVALID_GEOMETRY_ID ? 0 : rh.hit.instID[0];
    const internal::InstanceData& x = instances[inst];
    // Embree reports Ng = (v1 − v0) × (v2 − v0) in the instanced (object) frame.
    Vec3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    if (!x.identity) n = x.R_W_O * n;
    const float len2 = n.squaredNorm();
    out.t[i] = rh.ray.tfar;
    out.primitive_id[i] = rh.hit.primID;
    out.geometry_id[i] = x.geometry_id;
    out.normal[i] = len2 > 0.0f ? Vec3f(n / std::sqrt(len2)) : Vec3f::Zero();
    out.uv[i] = Vec2f(rh.hit.u, rh.hit.v);
  }
};

}  // namespace ngf::geometry

#endif  // NGF_SRC_GEOMETRY_RAY_CASTER_INTERNAL_H_
