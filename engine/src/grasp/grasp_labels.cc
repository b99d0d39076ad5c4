#include "ngf/grasp/grasp_labels.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <type_traits>
#include <unordered_map>

#include "ngf/core/checksum.h"
#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/core/warning.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/geometry/point_index.h"
#include "ngf/grasp/gripper.h"
#include "ngf/io/file.h"

namespace ngf::grasp {
namespace {

// Area-uniform samples thinned to one per `spacing` voxel (first sample wins).
std::vector<geometry::SurfaceSample> SpreadSamples(const TriangleMesh& mesh, double spacing,
                                                   Rng* rng) {
  const double area = geometry::SurfaceArea(mesh);
  const size_t n = static_cast<size_t>(std::clamp(12.0 * area / (spacing * spacing), 64.0, 4e6));
  std::vector<geometry::SurfaceSample> samples = geometry::SampleSurface(mesh, n, rng);
  std::unordered_map<uint64_t, size_t> voxel;
  std::vector<geometry::SurfaceSample> kept;
  for (const auto& s : samples) {
    const int64_t ix = static_cast<int64_t>(std::floor(s.point.x() / spacing));
    const int64_t iy = static_cast<int64_t>(std::floor(s.point.y() / spacing));
    const int64_t iz = static_cast<int64_t>(std::floor(s.point.z() / spacing));
    const uint64_t key = (static_cast<uint64_t>(ix & 0x1FFFFF) << 42) |
                         (static_cast<uint64_t>(iy & 0x1FFFFF) << 21) |
                         static_cast<uint64_t>(iz & 0x1FFFFF);
    if (voxel.emplace(key, kept.size()).second) kept.push_back(s);
  }
  return kept;
}

// The gripper volume of the collision labels, in the gripper frame relative
// to the grasp point: fingers and palm of the evaluation gripper plus an
// approach corridor of length L behind the palm.
inline bool InGripperVolume(float x, float y, float z, float half_w, float depth, float L) {
  if (std::abs(z) >= 0.01f) return false;
  const float ay = std::abs(y);
  if (ay >= half_w + 0.01f) return false;
  if (x <= -0.03f - L || x >= depth) return false;
  return !(x > -0.02f && ay <= half_w);  // the closing region between the fingers is free
}

float ReachRadius(float corridor) {
  const float back = std::max(0.03f + corridor, 0.04f);
  return std::sqrt(back * back + 0.06f * 0.06f + 0.01f * 0.01f) + 1e-3f;
}

// Rotation frames of the label grid: for view v, x = −view, y0/z0 the
// ViewpointToMatrix basis at angle 0; angle a rotates (y0, z0) about x.
struct ViewFrames {
  std::vector<Vec3f> x, y0, z0;
  float cos_a[kNumInPlaneAngles], sin_a[kNumInPlaneAngles];
  ViewFrames() {
    const auto& views = TemplateViews();
    for (int v = 0; v < kNumApproachViews; ++v) {
      const Mat3d R = ViewpointToMatrix(-views[v], 0.0);
      x.push_back(R.col(0).cast<float>());
      y0.push_back(R.col(1).cast<float>());
      z0.push_back(R.col(2).cast<float>());
    }
    for (int a = 0; a < kNumInPlaneAngles; ++a) {
      cos_a[a] = static_cast<float>(std::cos(InPlaneAngle(a)));
      sin_a[a] = static_cast<float>(std::sin(InPlaneAngle(a)));
    }
  }
};

const ViewFrames& Frames() {
  static const ViewFrames frames;
  return frames;
}

// Marks in `hit[flat]` the grasps (of `candidates`) at point p whose gripper
// volume contains any of `nearby` (points relative to p, in the same frame as
// the view frames after rotation by R_F_O). `candidates[flat]` selects which
// grasps to test; widths in metres.
void CheckCollisions(const std::vector<Vec3f>& nearby, const Eigen::Matrix3f& R_F_O,
                     const uint8_t* candidates, const uint8_t* width_mm, float corridor,
                     uint8_t* hit) {
  const ViewFrames& fr = Frames();
  std::vector<float> qx(nearby.size()), qy0(nearby.size()), qz0(nearby.size());
  std::vector<uint32_t> slab;
  for (int v = 0; v < kNumApproachViews; ++v) {
    bool any = false;
    for (int k = 0; k < kNumGraspsPerView && !any; ++k) any = candidates[v * kNumGraspsPerView + k];
    if (!any) continue;
    const Vec3f x = R_F_O * fr.x[v], y0 = R_F_O * fr.y0[v], z0 = R_F_O * fr.z0[v];
    size_t m = 0;
    for (const Vec3f& q : nearby) {
      const float px = q.dot(x);
      if (px <= -0.03f - corridor || px >= 0.04f) continue;
      qx[m] = px;
      qy0[m] = q.dot(y0);
      qz0[m] = q.dot(z0);
      ++m;
    }
    for (int a = 0; a < kNumInPlaneAngles; ++a) {
      const int base = (v * kNumInPlaneAngles + a) * kNumGraspDepths;
      bool any_a = false;
      for (int d = 0; d < kNumGraspDepths; ++d) any_a |= candidates[base + d] != 0;
      if (!any_a) continue;
      const float c = fr.cos_a[a], s = fr.sin_a[a];
      slab.clear();
      for (size_t i = 0; i < m; ++i) {
        const float z = -s * qy0[i] + c * qz0[i];
        if (std::abs(z) < 0.01f) slab.push_back(static_cast<uint32_t>(i));
      }
      for (int d = 0; d < kNumGraspDepths; ++d) {
        const int flat = base + d;
        if (!candidates[flat] || hit[flat]) continue;
        const float depth = static_cast<float>(GraspDepth(d));
        const float half_w = 0.5e-3f * width_mm[flat];
        for (uint32_t i : slab) {
          const float y = c * qy0[i] + s * qz0[i];
          const float z = -s * qy0[i] + c * qz0[i];
          if (InGripperVolume(qx[i], y, z, half_w, depth, corridor)) {
            hit[flat] = 1;
            break;
          }
        }
      }
    }
  }
}

// Cache files: magic, version, payload, then the FNV-1a checksum of everything before it. A
// reader verifies the checksum before it parses anything.
// Only scalars and padding-free element types are written as bytes: a struct's padding is
// indeterminate, so writing one would make the file differ between runs (it did, for the
// parameters).
template <typename T>
void WritePod(std::string* out, const T& v) {
  static_assert(std::is_arithmetic_v<T>);
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void WriteVec(std::string* out, const std::vector<T>& v) {
  static_assert(std::is_arithmetic_v<T> || std::is_same_v<T, Vec3f> ||
                std::is_same_v<T, GraspLabel>);
  static_assert(sizeof(Vec3f) == 3 * sizeof(float) && sizeof(GraspLabel) == 2);
  const uint64_t n = v.size();
  WritePod(out, n);
  out->append(reinterpret_cast<const char*>(v.data()), n * sizeof(T));
}

constexpr char kLabelMagic[8] = {'N', 'G', 'F', 'G', 'L', 'B', 'L', '1'};
constexpr char kCollisionMagic[8] = {'N', 'G', 'F', 'S', 'C', 'O', 'L', '1'};
// 2: with the checksum trailer. 3: the parameters field by field (no padding bytes).
constexpr uint32_t kFormatVersion = 3;

// Reads plain values from a checked byte range.
class CacheReader {
 public:
  CacheReader(std::string_view data, size_t end) : data_(data), end_(end) {}
  template <typename T>
  bool Pod(T* v) {
    if (end_ - pos_ < sizeof(T)) return false;
    std::memcpy(v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  // A length-prefixed array of at most max_elems, checked against the bytes present before
  // anything is allocated.
  template <typename T>
  bool Vec(std::vector<T>* v, uint64_t max_elems) {
    uint64_t n = 0;
    if (!Pod(&n) || n > max_elems || n > (end_ - pos_) / sizeof(T)) return false;
    v->resize(n);
    if (n == 0) return true;  // an empty vector's data() may be null: no memcpy
    std::memcpy(static_cast<void*>(v->data()), data_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return true;
  }
  bool AtEnd() const { return pos_ == end_; }

 private:
  std::string_view data_;
  size_t end_;
  size_t pos_ = 0;
};

// The payload of a cache file after its checksum is verified (the checksum's bytes excluded).
absl::StatusOr<size_t> VerifiedCacheSize(const std::string& path, std::string_view data) {
  if (data.size() < 8 + sizeof(uint32_t) + sizeof(uint64_t)) {
    return DataLoss(path, ": cache file too short (", data.size(), " bytes)");
  }
  const size_t body = data.size() - sizeof(uint64_t);
  uint64_t stored = 0;
  std::memcpy(&stored, data.data() + body, sizeof(stored));
  if (Fnv1a64(data.data(), body) != stored) {
    return DataLoss(path, ": cache checksum mismatch (corrupt or truncated file)");
  }
  return body;
}

// A reader past the magic and the version of a cache file whose checksum holds.
absl::StatusOr<CacheReader> OpenCache(std::string_view data, const std::string& path,
                                      const char* magic, const char* kind) {
  if (data.size() < 8 || std::memcmp(data.data(), magic, 8) != 0) {
    return DataLoss(path, ": not an ngf ", kind, " file (bad magic)");
  }
  NGF_ASSIGN_OR_RETURN(const size_t body, VerifiedCacheSize(path, data));
  CacheReader r(data, body);
  char read_magic[8];
  uint32_t version = 0;
  r.Pod(&read_magic);
  if (!r.Pod(&version) || version != kFormatVersion) {
    return DataLoss(path, ": ", kind, " format version ", version, ", expected ", kFormatVersion);
  }
  return r;
}

absl::Status WriteCacheFile(const std::string& path, std::string* data) {
  const uint64_t checksum = Fnv1a64(data->data(), data->size());
  WritePod(data, checksum);
  return io::WriteFileAtomic(path, *data);
}

void WriteParams(std::string* out, const GraspLabelParams& p) {
  WritePod(out, p.point_spacing_m);
  WritePod(out, static_cast<int32_t>(p.max_points));
  WritePod(out, p.collision_spacing_m);
  WritePod(out, p.max_width_m);
  WritePod(out, p.width_margin_m);
  WritePod(out, p.approach_corridor_m);
  WritePod(out, p.seed);
}

}  // namespace

uint64_t GraspLabelParams::Hash() const {
  uint64_t h = kFnv1aOffset;
  h = Fnv1a64(&point_spacing_m, sizeof(double), h);
  h = Fnv1a64(&max_points, sizeof(int), h);
  h = Fnv1a64(&collision_spacing_m, sizeof(double), h);
  h = Fnv1a64(&max_width_m, sizeof(double), h);
  h = Fnv1a64(&width_margin_m, sizeof(double), h);
  h = Fnv1a64(&approach_corridor_m, sizeof(double), h);
  h = Fnv1a64(&seed, sizeof(uint64_t), h);
  const uint32_t version = kFormatVersion;
  return Fnv1a64(&version, sizeof(version), h);
}

uint64_t MeshHash(const TriangleMesh& mesh) {
  uint64_t h = kFnv1aOffset;
  h = Fnv1a64(mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3f), h);
  h = Fnv1a64(mesh.faces.data(), mesh.faces.size() * sizeof(Triangle), h);
  return h;
}

absl::StatusOr<ObjectGraspLabels> ComputeObjectGraspLabels(
    const TriangleMesh& mesh, const GraspLabelParams& params,
    const std::function<void(size_t, size_t)>& progress) {
  NGF_RETURN_IF_ERROR(mesh.Validate());
  if (!(params.point_spacing_m > 0) || !(params.collision_spacing_m > 0) || params.max_points < 1 ||
      !(params.max_width_m > 0) || params.width_margin_m < 0 || params.approach_corridor_m < 0) {
    return InvalidArgument("grasp label params invalid: point_spacing_m=", params.point_spacing_m,
                           " collision_spacing_m=", params.collision_spacing_m,
                           " max_points=", params.max_points, " max_width_m=", params.max_width_m,
                           " width_margin_m=", params.width_margin_m,
                           " approach_corridor_m=", params.approach_corridor_m);
  }
  auto mesh_ptr = std::make_shared<const TriangleMesh>(mesh);
  NGF_ASSIGN_OR_RETURN(auto surface, ContactSurface::Create(mesh_ptr));

  ObjectGraspLabels out;
  out.mesh_hash = MeshHash(mesh);
  out.params = params;
  out.params_hash = params.Hash();
  Rng rng(DeriveSeed(params.seed, out.mesh_hash));
  std::vector<geometry::SurfaceSample> pts = SpreadSamples(mesh, params.point_spacing_m, &rng);
  if (pts.size() > static_cast<size_t>(params.max_points)) {
    for (size_t i = 0; i < static_cast<size_t>(params.max_points); ++i) {
      std::swap(pts[i], pts[i + rng.UniformInt(pts.size() - i)]);
    }
    pts.resize(params.max_points);
  }
  for (const auto& s : pts) {
    out.points.push_back(s.point);
    out.normals.push_back(s.normal);
  }
  for (const auto& s : SpreadSamples(mesh, params.collision_spacing_m, &rng)) {
    out.collision_points.push_back(s.point);
  }
  const geometry::PointIndex collision_index(out.collision_points,
                                             static_cast<float>(params.collision_spacing_m * 4));
  const size_t np = out.points.size();
  out.labels.assign(np * kNumGraspsPerPoint, GraspLabel{});
  const ViewFrames& fr = Frames();
  const float max_w = static_cast<float>(params.max_width_m);
  const float margin = static_cast<float>(params.width_margin_m);
  const float corridor = static_cast<float>(params.approach_corridor_m);
  std::atomic<size_t> done{0};
  std::mutex progress_mu;

  tbb::parallel_for(tbb::blocked_range<size_t>(0, np, 1), [&](const tbb::blocked_range<size_t>& r) {
    std::vector<Vec3f> centers(kNumGraspsPerPoint), axes(kNumGraspsPerPoint);
    std::vector<float> openings(kNumGraspsPerPoint, max_w);
    std::vector<JawContacts> contacts;
    std::vector<uint8_t> candidates(kNumGraspsPerPoint), width_mm(kNumGraspsPerPoint),
        hit(kNumGraspsPerPoint);
    std::vector<uint32_t> near_idx;
    std::vector<Vec3f> nearby;
    for (size_t p = r.begin(); p != r.end(); ++p) {
      const Vec3f& pt = out.points[p];
      for (int v = 0; v < kNumApproachViews; ++v) {
        for (int a = 0; a < kNumInPlaneAngles; ++a) {
          const Vec3f y = fr.cos_a[a] * fr.y0[v] + fr.sin_a[a] * fr.z0[v];
          for (int d = 0; d < kNumGraspDepths; ++d) {
            const int flat = FlatLabelIndex(v, a, d);
            centers[flat] = pt + static_cast<float>(GraspDepth(d)) * fr.x[v];
            axes[flat] = y;
          }
        }
      }
      surface->CloseJaws(centers, axes, openings, &contacts);
      GraspLabel* lab = &out.labels[p * kNumGraspsPerPoint];
      for (int flat = 0; flat < kNumGraspsPerPoint; ++flat) {
        candidates[flat] = 0;
        const JawContacts& c = contacts[flat];
        if (!c.found) continue;
        const float w = c.width() + margin;
        if (w > max_w + 1e-6f) continue;
        const double mu = ScanFriction(RequiredFriction(c), kLabelFrictionCoefficients);
        if (mu < 0) continue;
        const int tenths = static_cast<int>(std::lround(mu * 10));
        lab[flat].code = static_cast<uint8_t>(tenths);
        lab[flat].width_mm = static_cast<uint8_t>(std::clamp(std::lround(w * 1000.0f), 0l, 255l));
        width_mm[flat] = lab[flat].width_mm;
        candidates[flat] = 1;
      }
      near_idx.clear();
      collision_index.WithinRadius(pt, ReachRadius(corridor), &near_idx);
      nearby.clear();
      for (uint32_t i : near_idx) nearby.push_back(out.collision_points[i] - pt);
      std::fill(hit.begin(), hit.end(), 0);
      CheckCollisions(nearby, Eigen::Matrix3f::Identity(), candidates.data(), width_mm.data(),
                      corridor, hit.data());
      for (int flat = 0; flat < kNumGraspsPerPoint; ++flat) {
        // Invalid grasps are stored as colliding (never evaluated).
        if (!candidates[flat] || hit[flat]) lab[flat].code |= 0x10;
      }
      const size_t n_done = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mu);
        progress(n_done, np);
      }
    }
  });
  return out;
}

absl::Status SaveObjectGraspLabels(const std::string& path, const ObjectGraspLabels& l) {
  std::string data(kLabelMagic, sizeof(kLabelMagic));
  WritePod(&data, kFormatVersion);
  WritePod(&data, l.mesh_hash);
  WritePod(&data, l.params_hash);
  WriteParams(&data, l.params);
  WriteVec(&data, l.points);
  WriteVec(&data, l.normals);
  WriteVec(&data, l.collision_points);
  WriteVec(&data, l.labels);
  return WriteCacheFile(path, &data);
}

absl::StatusOr<ObjectGraspLabels> LoadObjectGraspLabels(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string data, io::ReadFile(path));
  return ParseObjectGraspLabels(data, path);
}

absl::StatusOr<ObjectGraspLabels> ParseObjectGraspLabels(std::string_view data,
                                                         const std::string& path) {
  NGF_ASSIGN_OR_RETURN(CacheReader r, OpenCache(data, path, kLabelMagic, "grasp label"));
  ObjectGraspLabels l;
  const uint64_t kMax = 1ull << 32;
  int32_t max_points = 0;
  GraspLabelParams& p = l.params;
  if (!r.Pod(&l.mesh_hash) || !r.Pod(&l.params_hash) || !r.Pod(&p.point_spacing_m) ||
      !r.Pod(&max_points) || !r.Pod(&p.collision_spacing_m) || !r.Pod(&p.max_width_m) ||
      !r.Pod(&p.width_margin_m) || !r.Pod(&p.approach_corridor_m) || !r.Pod(&p.seed) ||
      !r.Vec(&l.points, kMax) || !r.Vec(&l.normals, kMax) || !r.Vec(&l.collision_points, kMax) ||
      !r.Vec(&l.labels, kMax) || !r.AtEnd()) {
    return DataLoss(path, ": malformed grasp label file");
  }
  p.max_points = max_points;
  if (l.normals.size() != l.points.size() ||
      l.labels.size() != l.points.size() * kNumGraspsPerPoint) {
    return DataLoss(path, ": inconsistent array sizes (", l.points.size(), " points, ",
                    l.labels.size(), " labels)");
  }
  return l;
}

absl::StatusOr<std::shared_ptr<const ObjectGraspLabels>> LoadOrComputeObjectGraspLabels(
    const std::string& cache_dir, const std::string& name, const TriangleMesh& mesh,
    const GraspLabelParams& params, const std::function<void(size_t, size_t)>& progress) {
  const uint64_t mh = MeshHash(mesh), ph = params.Hash();
  char suffix[64];
  std::snprintf(suffix, sizeof(suffix), "_%016llx_%016llx.ngl", static_cast<unsigned long long>(mh),
                static_cast<unsigned long long>(ph));
  NGF_RETURN_IF_ERROR(io::ValidatePathComponent(name, "grasp label cache name"));
  const std::string path = cache_dir + "/" + name + suffix;
  if (std::filesystem::exists(path)) {
    auto loaded = LoadObjectGraspLabels(path);
    if (loaded.ok() && loaded->mesh_hash == mh && loaded->params_hash == ph) {
      return std::make_shared<const ObjectGraspLabels>(std::move(*loaded));
    }
    Warn(loaded.ok() ? absl::StrCat(path, ": cache is for another mesh or parameters; recomputing")
                     : absl::StrCat(loaded.status().message(), "; recomputing"));
  }
  NGF_ASSIGN_OR_RETURN(ObjectGraspLabels computed,
                       ComputeObjectGraspLabels(mesh, params, progress));
  NGF_RETURN_IF_ERROR(io::EnsureDirectory(cache_dir));
  NGF_RETURN_IF_ERROR(SaveObjectGraspLabels(path, computed));
  return std::make_shared<const ObjectGraspLabels>(std::move(computed));
}

uint64_t SceneHash(const std::vector<PosedLabels>& objects) {
  uint64_t h = kFnv1aOffset;
  for (const auto& o : objects) {
    h = Fnv1a64(&o.labels->mesh_hash, sizeof(uint64_t), h);
    h = Fnv1a64(&o.labels->params_hash, sizeof(uint64_t), h);
    const Mat4d m = o.T_W_O.matrix();
    h = Fnv1a64(m.data(), sizeof(double) * 16, h);
  }
  return h;
}

SceneCollisionLabels ComputeSceneCollisionLabels(const std::vector<PosedLabels>& objects,
                                                 double approach_corridor_m) {
  SceneCollisionLabels out;
  out.scene_hash = SceneHash(objects);
  const float corridor = static_cast<float>(approach_corridor_m);
  // All collision points of the scene in W, with their owner.
  std::vector<Vec3f> all;
  std::vector<uint32_t> owner;
  for (size_t i = 0; i < objects.size(); ++i) {
    const Eigen::Matrix3f R = objects[i].T_W_O.R().cast<float>();
    const Vec3f t = objects[i].T_W_O.t().cast<float>();
    for (const Vec3f& q : objects[i].labels->collision_points) {
      all.push_back(R * q + t);
      owner.push_back(static_cast<uint32_t>(i));
    }
  }
  const geometry::PointIndex index(all, 0.016f);
  out.bits.resize(objects.size());
  const float reach = ReachRadius(corridor);
  const ViewFrames& fr = Frames();
  for (size_t i = 0; i < objects.size(); ++i) {
    const ObjectGraspLabels& l = *objects[i].labels;
    const size_t np = l.num_points();
    out.bits[i].assign((np * kNumGraspsPerPoint + 63) / 64, 0);
    const Eigen::Matrix3f R = objects[i].T_W_O.R().cast<float>();
    const Vec3f t = objects[i].T_W_O.t().cast<float>();
    std::vector<std::vector<uint8_t>> point_hits(np);
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, np, 4), [&](const tbb::blocked_range<size_t>& r) {
          std::vector<uint8_t> candidates(kNumGraspsPerPoint), width_mm(kNumGraspsPerPoint);
          std::vector<uint32_t> near_idx;
          std::vector<Vec3f> nearby;
          for (size_t p = r.begin(); p != r.end(); ++p) {
            std::vector<uint8_t>& hit = point_hits[p];
            hit.assign(kNumGraspsPerPoint, 0);
            const Vec3f pw = R * l.points[p] + t;
            bool any = false;
            for (int flat = 0; flat < kNumGraspsPerPoint; ++flat) {
              const GraspLabel& g = l.label(p, flat);
              candidates[flat] = g.valid() && !g.self_collision();
              width_mm[flat] = g.width_mm;
              any |= candidates[flat] != 0;
              if (!candidates[flat]) hit[flat] = 1;
            }
            if (!any) continue;
            // Table: the lowest corner of the gripper's bounding box below z = 0.
            if (pw.z() < reach) {
              for (int v = 0; v < kNumApproachViews; ++v) {
                const Vec3f x = R * fr.x[v], y0 = R * fr.y0[v], z0 = R * fr.z0[v];
                for (int a = 0; a < kNumInPlaneAngles; ++a) {
                  const float c = fr.cos_a[a], s = fr.sin_a[a];
                  const float yz = c * y0.z() + s * z0.z();
                  const float zz = -s * y0.z() + c * z0.z();
                  for (int d = 0; d < kNumGraspDepths; ++d) {
                    const int flat = FlatLabelIndex(v, a, d);
                    if (!candidates[flat]) continue;
                    const float depth = static_cast<float>(GraspDepth(d));
                    const float x_lo = -0.03f - corridor, x_hi = depth;
                    const float half_w = 0.5e-3f * width_mm[flat] + 0.01f;
                    const float min_z = pw.z() + std::min(x_lo * x.z(), x_hi * x.z()) -
                                        half_w * std::abs(yz) - 0.01f * std::abs(zz);
                    if (min_z < 0.0f && std::abs(pw.x()) <= 0.5f && std::abs(pw.y()) <= 0.5f) {
                      hit[flat] = 1;
                      candidates[flat] = 0;
                    }
                  }
                }
              }
            }
            near_idx.clear();
            index.WithinRadius(pw, reach, &near_idx);
            nearby.clear();
            for (uint32_t k : near_idx) {
              if (owner[k] != i) nearby.push_back(all[k] - pw);
            }
            if (nearby.empty()) continue;
            std::vector<uint8_t> scene_hit(kNumGraspsPerPoint, 0);
            CheckCollisions(nearby, R, candidates.data(), width_mm.data(), corridor,
                            scene_hit.data());
            for (int flat = 0; flat < kNumGraspsPerPoint; ++flat) hit[flat] |= scene_hit[flat];
          }
        });
    for (size_t p = 0; p < np; ++p) {
      for (int flat = 0; flat < kNumGraspsPerPoint; ++flat) {
        if (point_hits[p][flat]) {
          const size_t g = p * kNumGraspsPerPoint + flat;
          out.bits[i][g >> 6] |= 1ull << (g & 63);
        }
      }
    }
  }
  return out;
}

absl::Status SaveSceneCollisionLabels(const std::string& path, const SceneCollisionLabels& c) {
  std::string data(kCollisionMagic, sizeof(kCollisionMagic));
  WritePod(&data, kFormatVersion);
  WritePod(&data, c.scene_hash);
  const uint64_t n = c.bits.size();
  WritePod(&data, n);
  for (const auto& b : c.bits) WriteVec(&data, b);
  return WriteCacheFile(path, &data);
}

absl::StatusOr<SceneCollisionLabels> LoadSceneCollisionLabels(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string data, io::ReadFile(path));
  return ParseSceneCollisionLabels(data, path);
}

absl::StatusOr<SceneCollisionLabels> ParseSceneCollisionLabels(std::string_view data,
                                                               const std::string& path) {
  NGF_ASSIGN_OR_RETURN(CacheReader r, OpenCache(data, path, kCollisionMagic, "scene collision"));
  SceneCollisionLabels c;
  uint64_t n = 0;
  if (!r.Pod(&c.scene_hash) || !r.Pod(&n) || n > 4096) {
    return DataLoss(path, ": malformed scene collision file");
  }
  c.bits.resize(n);
  for (auto& b : c.bits) {
    if (!r.Vec(&b, 1ull << 32)) return DataLoss(path, ": malformed scene collision file");
  }
  if (!r.AtEnd()) return DataLoss(path, ": malformed scene collision file (trailing bytes)");
  return c;
}

}  // namespace ngf::grasp
