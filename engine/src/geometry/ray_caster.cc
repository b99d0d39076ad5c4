#include "ngf/geometry/ray_caster.h"

#include <embree3/rtcore.h>
#include <emmintrin.h>
#include <pmmintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <xmmintrin.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "geometry/ray_caster_internal.h"
#include "ngf/core/status.h"

namespace ngf::geometry {

using internal::ArraysOf;
using internal::CameraRays;
using internal::HitArrays;
using internal::InitRay;
using internal::InitRayHit;
using internal::InstanceData;
using internal::kInf;
using internal::kStreamSize;
using internal::kTileSize;
using internal::NormalizeRange;
using internal::PrepareCamera;
using internal::PrepareRays;
using internal::RayValid;
using internal::ScopedFlushDenormals;
using internal::StoreMiss;
using internal::StoreMisses;
using internal::Tile;
using internal::TileAt;

namespace {

// ---------------------------------------------------------------------------
// The process-wide Embree device.

// The message of the last Embree error raised on this thread (Embree reports
// errors per thread through the device's error callback).
thread_local std::string t_last_embree_error;

const char* EmbreeErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN:
      return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION:
      return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED:
      return "RTC_ERROR_CANCELLED";
  }
  return "RTC_ERROR_?";
}

void EmbreeErrorCallback(void* /*user_ptr*/, RTCError code, const char* message) {
  t_last_embree_error = absl::StrCat(EmbreeErrorName(code), message != nullptr ? ": " : "",
                                     message != nullptr ? message : "");
}

// Created on first use (thread-safe static initialisation) and never released:
// scenes may live in other statics until exit. Null when Embree failed.
//
// No "start_threads=1": with Embree's TBB tasking that option makes
// rtcNewDevice wait on a barrier until every hardware thread has joined, which
// deadlocks when a tbb::global_control limits parallelism below the hardware
// concurrency (observed: `ngf bench raycast --threads=1` hung in rtcNewDevice)
// or when a TBB worker is itself blocked waiting for this initialisation.
// Without it, the TBB workers simply start on the first parallel query.
RTCDevice Device() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice("verbose=0");
    if (d == nullptr) {
      t_last_embree_error =
          absl::StrCat("rtcNewDevice failed: ", EmbreeErrorName(rtcGetDeviceError(nullptr)));
      return d;
    }
    rtcSetDeviceErrorFunction(d, &EmbreeErrorCallback, nullptr);
    return d;
  }();
  return device;
}

// OK unless Embree recorded an error on this thread since the last check.
absl::Status CheckEmbree(RTCDevice device, absl::string_view what) {
  const RTCError code = rtcGetDeviceError(device);
  if (code == RTC_ERROR_NONE) return absl::OkStatus();
  return Internal("Embree failed while ", what, ": ",
                  t_last_embree_error.empty() ? EmbreeErrorName(code) : t_last_embree_error);
}

}  // namespace

// ---------------------------------------------------------------------------
// Private state.

void RayHits::Resize(size_t n) {
  t.resize(n);
  primitive_id.resize(n);
  geometry_id.resize(n);
  normal.resize(n);
  uv.resize(n);
}

void ClosestPoints::Resize(size_t n) {
  point.resize(n);
  distance.resize(n);
  primitive_id.resize(n);
  geometry_id.resize(n);
}

// ---------------------------------------------------------------------------
// MeshShape.

MeshShape::~MeshShape() = default;

absl::StatusOr<std::shared_ptr<const MeshShape>> MeshShape::Create(
    std::shared_ptr<const TriangleMesh> mesh) {
  if (mesh == nullptr) return InvalidArgument("MeshShape::Create: mesh is null");
  NGF_RETURN_IF_ERROR(Annotate(mesh->Validate(), "MeshShape::Create"));
  if (mesh->faces.empty()) {
    return InvalidArgument("MeshShape::Create: mesh has no faces (", mesh->vertices.size(),
                           " vertices)");
  }
  if (mesh->faces.size() >= kInvalidId || mesh->vertices.size() >= kInvalidId) {
    return InvalidArgument("MeshShape::Create: mesh too large for 32-bit ids (", mesh->faces.size(),
                           " faces, ", mesh->vertices.size(), " vertices)");
  }
  RTCDevice device = Device();
  if (device == nullptr) return Internal("Embree device unavailable: ", t_last_embree_error);
  rtcGetDeviceError(device);  // clear a stale error of this thread

  auto impl = std::make_unique<Impl>();
  const size_t nv = mesh->vertices.size();
  impl->vertices.resize(3 * nv + 1, 0.0f);
  for (size_t i = 0; i < nv; ++i) {
    impl->vertices[3 * i + 0] = mesh->vertices[i].x();
    impl->vertices[3 * i + 1] = mesh->vertices[i].y();
    impl->vertices[3 * i + 2] = mesh->vertices[i].z();
  }

  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  if (geometry == nullptr) return CheckEmbree(device, "creating a triangle geometry");
  // Both buffers are shared, not copied: the vertices live in Impl, the index
  // triples in the mesh (kept alive by MeshShape::mesh_).
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                             impl->vertices.data(), 0, 3 * sizeof(float), nv);
  static_assert(sizeof(Triangle) == 3 * sizeof(uint32_t));
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                             mesh->faces.data(), 0, sizeof(Triangle), mesh->faces.size());
  rtcCommitGeometry(geometry);
  impl->scene = rtcNewScene(device);
  if (impl->scene != nullptr) {
    rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_MEDIUM);
    rtcSetSceneFlags(impl->scene, RTC_SCENE_FLAG_ROBUST);
    rtcAttachGeometryByID(impl->scene, geometry, 0);
  }
  rtcReleaseGeometry(geometry);
  NGF_RETURN_IF_ERROR(CheckEmbree(device, "setting up a mesh scene"));
  {
    ScopedFlushDenormals flush;
    rtcCommitScene(impl->scene);
  }
  NGF_RETURN_IF_ERROR(
      CheckEmbree(device, absl::StrCat("building the BVH of ", mesh->faces.size(), " triangles")));

  std::shared_ptr<MeshShape> shape(new MeshShape());
  shape->mesh_ = std::move(mesh);
  shape->impl_ = std::move(impl);
  return std::shared_ptr<const MeshShape>(std::move(shape));
}

// ---------------------------------------------------------------------------
// RayScene construction.

RayScene::~RayScene() {
  impl_.reset();  // release the top-level scene before the shapes it instances
}

absl::StatusOr<std::shared_ptr<const RayScene>> RayScene::Build(std::vector<Instance> instances) {
  for (size_t i = 0; i < instances.size(); ++i) {
    const Instance& in = instances[i];
    if (in.shape == nullptr) {
      return InvalidArgument("RayScene::Build: instance ", i, " has no shape");
    }
    if (!in.T_W_O.R().allFinite() || !in.T_W_O.t().allFinite()) {
      return InvalidArgument("RayScene::Build: instance ", i,
                             " pose is not finite: ", in.T_W_O.DebugString());
    }
    const Mat3d& R = in.T_W_O.R();
    const double ortho = (R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff();
    if (ortho > 1e-5 || R.determinant() < 0) {
      return InvalidArgument("RayScene::Build: instance ", i,
                             " pose rotation is not a rotation (max |R^T R - I| = ", ortho,
                             ", det = ", R.determinant(), ")");
    }
  }
  RTCDevice device = Device();
  if (device == nullptr) return Internal("Embree device unavailable: ", t_last_embree_error);
  rtcGetDeviceError(device);

  std::shared_ptr<RayScene> scene(new RayScene());
  auto impl = std::make_unique<Impl>();
  impl->instances.resize(instances.size());
  size_t num_triangles = 0;
  Bounds3f bounds;
  for (size_t i = 0; i < instances.size(); ++i) {
    const Instance& in = instances[i];
    InstanceData& x = impl->instances[i];
    x.R_W_O = in.T_W_O.R().cast<float>();
    x.R_O_W = x.R_W_O.transpose();
    x.t_W_O = in.T_W_O.t().cast<float>();
    x.identity = in.T_W_O.R() == Mat3d::Identity() && in.T_W_O.t() == Vec3d::Zero();
    x.geometry_id = in.geometry_id;
    x.vertices = in.shape->impl().vertices.data();
    x.faces = in.shape->mesh().faces.data();
    const TriangleMesh& mesh = in.shape->mesh();
    num_triangles += mesh.faces.size();
    if (x.identity) {
      bounds.Extend(mesh.Bounds());
    } else {
      for (const Vec3f& v : mesh.vertices) {
        bounds.Extend((in.T_W_O * v.cast<double>()).cast<float>());
      }
    }
  }

  if (instances.size() == 1 && impl->instances[0].identity) {
    // One mesh in the world frame: trace its own scene, skipping an instance level.
    impl->scene = instances[0].shape->impl().scene;
    rtcRetainScene(impl->scene);
  } else {
    impl->scene = rtcNewScene(device);
    if (impl->scene == nullptr) return CheckEmbree(device, "creating the instance scene");
    rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_MEDIUM);
    rtcSetSceneFlags(impl->scene, RTC_SCENE_FLAG_ROBUST);
    for (size_t i = 0; i < instances.size(); ++i) {
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      if (g == nullptr) {
        return CheckEmbree(device, absl::StrCat("creating the Embree instance of instance ", i));
      }
      rtcSetGeometryInstancedScene(g, instances[i].shape->impl().scene);
      // 3x4 column-major [R | t], object → world.
      float xfm[12];
      const Mat3d& R = instances[i].T_W_O.R();
      const Vec3d& t = instances[i].T_W_O.t();
      for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) xfm[3 * c + r] = static_cast<float>(R(r, c));
      }
      for (int r = 0; r < 3; ++r) xfm[9 + r] = static_cast<float>(t(r));
      rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
      rtcCommitGeometry(g);
      rtcAttachGeometryByID(impl->scene, g, static_cast<unsigned int>(i));
      rtcReleaseGeometry(g);
      NGF_RETURN_IF_ERROR(CheckEmbree(device, absl::StrCat("adding instance ", i)));
    }
    {
      ScopedFlushDenormals flush;
      rtcCommitScene(impl->scene);
    }
    NGF_RETURN_IF_ERROR(CheckEmbree(
        device, absl::StrCat("building the instance BVH of ", instances.size(), " instances")));
  }

  scene->instances_ = std::move(instances);
  scene->num_triangles_ = num_triangles;
  scene->bounds_ = bounds;
  scene->impl_ = std::move(impl);
  return std::shared_ptr<const RayScene>(std::move(scene));
}

absl::StatusOr<std::shared_ptr<const RayScene>> RayScene::FromMesh(
    std::shared_ptr<const TriangleMesh> mesh) {
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const MeshShape> shape, MeshShape::Create(std::move(mesh)));
  std::vector<Instance> instances(1);
  instances[0].shape = std::move(shape);
  return Build(std::move(instances));
}

// ---------------------------------------------------------------------------
// Arbitrary ray batches.

void RayScene::CastRays(absl::Span<const Vec3f> origins, absl::Span<const Vec3f> directions,
                        RayHits* hits, float t_near, float t_far) const {
  const size_t n = PrepareRays(origins, directions, &t_near, &t_far, hits);
  if (n == 0) return;
  const HitArrays out = ArraysOf(hits);
  const Impl& impl = *impl_;
  const size_t num_streams = (n + kStreamSize - 1) / kStreamSize;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, num_streams), [&](const auto& range) {
    ScopedFlushDenormals flush;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);  // INCOHERENT: arbitrary rays
    alignas(64) RTCRayHit rays[kStreamSize];
    uint32_t index[kStreamSize];
    for (size_t s = range.begin(); s != range.end(); ++s) {
      const size_t begin = s * kStreamSize;
      const size_t end = std::min(begin + kStreamSize, n);
      unsigned int m = 0;
      for (size_t i = begin; i < end; ++i) {
        if (!RayValid(origins[i], directions[i])) {
          StoreMiss(out, i);
          continue;
        }
        InitRayHit(origins[i].data(), directions[i].data(), t_near, t_far, &rays[m]);
        index[m++] = static_cast<uint32_t>(i - begin);
      }
      rtcIntersect1M(impl.scene, &context, rays, m, sizeof(RTCRayHit));
      for (unsigned int k = 0; k < m; ++k) impl.StoreHit(rays[k], out, begin + index[k]);
    }
  });
}

// ---------------------------------------------------------------------------
// Camera rays.

void RayScene::CastCamera(const CameraIntrinsics& intrinsics, const SE3& T_W_C, RayHits* hits,
                          float t_near, float t_far) const {
  CameraRays gen;
  if (!PrepareCamera(intrinsics, T_W_C, &t_near, &t_far, hits, &gen)) return;
  const HitArrays out = ArraysOf(hits);
  const Impl& impl = *impl_;
  const int width = gen.width(), height = gen.height();
  const int tiles_x = (width + kTileSize - 1) / kTileSize;
  const int tiles_y = (height + kTileSize - 1) / kTileSize;
  const size_t num_tiles = static_cast<size_t>(tiles_x) * tiles_y;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, num_tiles), [&](const auto& range) {
    ScopedFlushDenormals flush;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit rays[kStreamSize];
    size_t index[kStreamSize];
    for (size_t tile = range.begin(); tile != range.end(); ++tile) {
      const Tile t = TileAt(tile, tiles_x, tiles_y, width, height);
      // The stream holds the tile as four 4×4 quads, one after the other:
      // Embree cuts a coherent stream into 16-ray packets in stream order
      // (AVX-512), and square packets have the tightest frusta.
      unsigned int m = 0;
      for (int q = 0; q < 4; ++q) {
        const int qu = t.u0 + (q & 1) * 4, qv = t.v0 + (q >> 1) * 4;
        for (int v = qv; v < std::min(qv + 4, t.v0 + t.h); ++v) {
          for (int u = qu; u < std::min(qu + 4, t.u0 + t.w); ++u) {
            gen.Make(u, v, t_near, t_far, &rays[m]);
            index[m++] = static_cast<size_t>(v) * width + u;
          }
        }
      }
      rtcIntersect1M(impl.scene, &context, rays, m, sizeof(RTCRayHit));
      for (unsigned int k = 0; k < m; ++k) impl.StoreHit(rays[k], out, index[k]);
    }
  });
}

// ---------------------------------------------------------------------------
// Occlusion.

void RayScene::Occluded(absl::Span<const Vec3f> origins, absl::Span<const Vec3f> directions,
                        std::vector<uint8_t>* occluded, float t_near, float t_far) const {
  const size_t n = std::min(origins.size(), directions.size());
  occluded->assign(std::max(origins.size(), directions.size()), 0);
  if (!NormalizeRange(&t_near, &t_far)) return;
  uint8_t* out = occluded->data();
  const Impl& impl = *impl_;
  const size_t num_streams = (n + kStreamSize - 1) / kStreamSize;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, num_streams), [&](const auto& range) {
    ScopedFlushDenormals flush;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    alignas(64) RTCRay rays[kStreamSize];
    uint32_t index[kStreamSize];
    for (size_t s = range.begin(); s != range.end(); ++s) {
      const size_t begin = s * kStreamSize;
      const size_t end = std::min(begin + kStreamSize, n);
      unsigned int m = 0;
      for (size_t i = begin; i < end; ++i) {
        if (!RayValid(origins[i], directions[i])) continue;
        InitRay(origins[i].data(), directions[i].data(), t_near, t_far, &rays[m]);
        index[m++] = static_cast<uint32_t>(i - begin);
      }
      rtcOccluded1M(impl.scene, &context, rays, m, sizeof(RTCRay));
      // Embree sets tfar to −inf for occluded rays.
      for (unsigned int k = 0; k < m; ++k) out[begin + index[k]] = rays[k].tfar == -kInf ? 1 : 0;
    }
  });
}

// ---------------------------------------------------------------------------
// Closest points.

namespace {

// The point of triangle (a, b, c) closest to p. Classifies p against the
// Voronoi regions of the vertices and edges (signs of the projections onto
// the edge directions); otherwise p projects inside the face.
Vec3f ClosestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0f && d2 <= 0.0f) return a;
  const Vec3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0f && d4 <= d3) return b;
  const Vec3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0f && d5 <= d6) return c;
  // Barycentric-style region values (each is twice a signed sub-area times
  // twice the face area).
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) return a + ab * (d1 / (d1 - d3));
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.0f && d4 - d3 >= 0.0f && d5 - d6 >= 0.0f) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const float sum = va + vb + vc;
  if (!(sum > 0.0f)) {
    // Degenerate (collinear) triangle that fell through: nearest of its edges.
    auto on_segment = [&p](const Vec3f& s, const Vec3f& e) {
      const Vec3f se = e - s;
      const float len2 = se.squaredNorm();
      const float t = len2 > 0.0f ? std::clamp((p - s).dot(se) / len2, 0.0f, 1.0f) : 0.0f;
      return Vec3f(s + t * se);
    };
    Vec3f best = on_segment(a, b);
    for (const Vec3f& q : {on_segment(b, c), on_segment(c, a)}) {
      if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
    }
    return best;
  }
  const float inv = 1.0f / sum;
  return a + ab * (vb * inv) + ac * (vc * inv);
}

struct ClosestPointQuery {
  const std::vector<InstanceData>* instances;
  Vec3f p_W;
  float best_d2;
  bool found = false;
  Vec3f best_O = Vec3f::Zero();
  uint32_t primitive = kInvalidId;
  uint32_t instance = kInvalidId;
};

// Called by rtcPointQuery for every triangle of a BVH leaf near the query.
// args->query is the world-space query; inside an instance the context holds
// its id. Distances are computed in the object frame (poses are rigid, so they
// equal world distances) and the world-space radius is shrunk on improvement.
bool ClosestPointCallback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<ClosestPointQuery*>(args->userPtr);
  const RTCPointQueryContext* ctx = args->context;
  const uint32_t inst = ctx->instStackSize > 0 ? ctx->instID[ctx->instStackSize - 1] : 0;
  const InstanceData& x = (*q->instances)[inst];
  const Vec3f p_O = x.identity ? q->p_W : Vec3f(x.R_O_W * (q->p_W - x.t_W_O));
  const Triangle& f = x.faces[args->primID];
  const Eigen::Map<const Vec3f> a(x.vertices + 3 * size_t{f[0]});
  const Eigen::Map<const Vec3f> b(x.vertices + 3 * size_t{f[1]});
  const Eigen::Map<const Vec3f> c(x.vertices + 3 * size_t{f[2]});
  const Vec3f cp = ClosestPointOnTriangle(p_O, a, b, c);
  const float d2 = (cp - p_O).squaredNorm();
  if (d2 < q->best_d2 || (!q->found && d2 <= q->best_d2)) {
    q->best_d2 = d2;
    q->found = true;
    q->best_O = cp;
    q->primitive = args->primID;
    q->instance = inst;
    args->query->radius = std::sqrt(d2);
    return true;
  }
  return false;
}

}  // namespace

void RayScene::ComputeClosestPoints(absl::Span<const Vec3f> points, ClosestPoints* out,
                                    float max_distance) const {
  const size_t n = points.size();
  out->Resize(n);
  const bool range_ok = max_distance >= 0.0f;  // false for NaN
  const Impl& impl = *impl_;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 64), [&](const auto& range) {
    ScopedFlushDenormals flush;
    for (size_t i = range.begin(); i != range.end(); ++i) {
      ClosestPointQuery q{&impl.instances, points[i], max_distance * max_distance};
      if (range_ok && points[i].allFinite()) {
        RTCPointQuery query;
        query.x = points[i].x();
        query.y = points[i].y();
        query.z = points[i].z();
        query.radius = max_distance;
        query.time = 0.0f;
        RTCPointQueryContext context;
        rtcInitPointQueryContext(&context);
        rtcPointQuery(impl.scene, &query, &context, &ClosestPointCallback, &q);
      }
      if (q.found) {
        const InstanceData& x = impl.instances[q.instance];
        out->point[i] = x.identity ? q.best_O : Vec3f(x.R_W_O * q.best_O + x.t_W_O);
        out->distance[i] = std::sqrt(q.best_d2);
        out->primitive_id[i] = q.primitive;
        out->geometry_id[i] = x.geometry_id;
      } else {
        out->point[i].setZero();
        out->distance[i] = kInf;
        out->primitive_id[i] = kInvalidId;
        out->geometry_id[i] = kInvalidId;
      }
    }
  });
}

// ---------------------------------------------------------------------------
// Brute force and misc.

int RayCasterThreads() {
  // The current arena's concurrency, capped by any active tbb::global_control.
  const size_t limit =
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  return static_cast<int>(
      std::min<size_t>(static_cast<size_t>(tbb::this_task_arena::max_concurrency()), limit));
}

}  // namespace ngf::geometry
