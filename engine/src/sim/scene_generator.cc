#include "ngf/sim/scene_generator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "support_polygon.h"

namespace ngf::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Uniformly random rotation (Shoemake's method).
Mat3d RandomRotation(Rng& rng) {
  const double u1 = rng.Uniform(), u2 = rng.Uniform(), u3 = rng.Uniform();
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const Quatd q(b * std::cos(2 * M_PI * u3), a * std::sin(2 * M_PI * u2),
                a * std::cos(2 * M_PI * u2), b * std::sin(2 * M_PI * u3));
  return q.normalized().toRotationMatrix();
}

std::vector<std::pair<uint32_t, uint32_t>> UniqueEdges(const TriangleMesh& mesh) {
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  edges.reserve(mesh.faces.size() * 3);
  for (const Triangle& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a = f[k], b = f[(k + 1) % 3];
      if (a > b) std::swap(a, b);
      edges.emplace_back(a, b);
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

std::vector<Vec3f> TransformVertices(const TriangleMesh& mesh, const SE3& T) {
  const Eigen::Matrix3f R = T.R().cast<float>();
  const Vec3f t = T.t().cast<float>();
  std::vector<Vec3f> out(mesh.vertices.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = R * mesh.vertices[i] + t;
  return out;
}

struct Placed {
  std::shared_ptr<const LibraryObject> object;
  SE3 T_W_O;
  std::vector<Vec3f> vertices_W;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  Bounds3f box;
  Vec3d com_W;
};

// True when any edge in `edges` of `vertices` crosses a surface of `scene`.
bool AnyEdgeCrosses(const geometry::RayScene& scene, const std::vector<Vec3f>& vertices,
                    const std::vector<std::pair<uint32_t, uint32_t>>& edges,
                    const Bounds3f& region) {
  std::vector<Vec3f> origins, dirs;
  for (const auto& [a, b] : edges) {
    const Vec3f& pa = vertices[a];
    const Vec3f& pb = vertices[b];
    if (!region.Contains(pa) && !region.Contains(pb)) continue;
    origins.push_back(pa);
    dirs.push_back(pb - pa);
  }
  if (origins.empty()) return false;
  std::vector<uint8_t> occluded;
  scene.Occluded(origins, dirs, &occluded, 0.0f, 1.0f);
  return std::any_of(occluded.begin(), occluded.end(), [](uint8_t o) { return o != 0; });
}

class Generator {
 public:
  Generator(const ObjectLibrary& library, const SceneGeneratorConfig& config, Rng rng)
      : library_(library), config_(config), rng_(rng) {}

  // Places `object`; returns false when no stable, collision-free position was found.
  absl::StatusOr<bool> Place(const std::shared_ptr<const LibraryObject>& object) {
    const Mat3d settled = SettleOnPlane(*object, RandomRotation(rng_), config_.support_tolerance_m);
    const std::vector<std::pair<uint32_t, uint32_t>> edges = UniqueEdges(*object->mesh);
    const double half = config_.area_size_m / 2;
    for (int attempt = 0; attempt < config_.max_attempts_per_object; ++attempt) {
      const Mat3d R = SE3::RotZ(rng_.Uniform(0, 2 * M_PI)).R() * settled;
      // Footprint radius of the rotated object.
      Bounds3d local;
      for (const Vec3f& v : object->mesh->vertices) local.Extend(R * v.cast<double>());
      const Vec3d com_rot = R * object->center_of_mass_O;
      const double radius = 0.5 * std::max(local.Size().x(), local.Size().y());
      Vec2d p;
      // Later attempts fall back to free placement so that crowded scenes still fill up.
      const bool cluster = !placed_.empty() && attempt < config_.max_attempts_per_object / 2 &&
                           rng_.Bernoulli(config_.cluster_probability);
      if (cluster) {
        const Placed& other = placed_[rng_.UniformInt(placed_.size())];
        const double other_radius = 0.5 * std::max(other.box.Size().x(), other.box.Size().y());
        const double ang = rng_.Uniform(0, 2 * M_PI);
        const double dist = (radius + other_radius) * rng_.Uniform(0.3, 1.0);
        p = other.com_W.head<2>() + dist * Vec2d(std::cos(ang), std::sin(ang));
        p = p.cwiseMax(Vec2d(-half, -half)).cwiseMin(Vec2d(half, half));
      } else {
        p = Vec2d(rng_.Uniform(-half, half), rng_.Uniform(-half, half));
      }
      double top = 0;
      for (const Placed& o : placed_) top = std::max<double>(top, o.box.max.z());
      const Vec3d t(p.x() - com_rot.x(), p.y() - com_rot.y(), top + 0.01 - local.min.z());
      NGF_ASSIGN_OR_RETURN(const bool accepted, TryDrop(*object, edges, SE3(R, t)));
      if (accepted) return true;
    }
    return false;
  }
  int num_placed() const { return static_cast<int>(placed_.size()); }

  std::vector<SceneObject> Result() const {
    std::vector<SceneObject> out;
    for (const Placed& o : placed_) out.push_back({o.object->info.id, o.T_W_O});
    return out;
  }

 private:
  absl::StatusOr<bool> TryDrop(const LibraryObject& object,
                               const std::vector<std::pair<uint32_t, uint32_t>>& edges,
                               const SE3& T_start) {
    const std::vector<Vec3f> verts = TransformVertices(*object.mesh, T_start);
    Bounds3f box;
    for (const Vec3f& v : verts) box.Extend(v);
    const size_t nv = verts.size();
    std::vector<float> down(nv, kInf);
    float d_obj = kInf;
    std::vector<Vec3f> up_origins;
    std::vector<float> up_t;
    if (scene_) {
      geometry::RayHits hits;
      std::vector<Vec3f> dirs(nv, Vec3f(0, 0, -1));
      scene_->CastRays(verts, dirs, &hits);
      for (size_t i = 0; i < nv; ++i) {
        down[i] = hits.t[i];
        d_obj = std::min(d_obj, down[i]);
      }
      // Placed vertices under the new object's footprint, cast upward onto it.
      Bounds3f column = box.Padded(1e-3f);
      column.min.z() = -1.0f;
      for (const Placed& o : placed_) {
        for (const Vec3f& v : o.vertices_W) {
          if (column.Contains(v)) up_origins.push_back(v);
        }
      }
      if (!up_origins.empty()) {
        NGF_ASSIGN_OR_RETURN(auto single, geometry::RayScene::Build({{object.shape, T_start, 0}}));
        std::vector<Vec3f> dirs_up(up_origins.size(), Vec3f(0, 0, 1));
        single->CastRays(up_origins, dirs_up, &hits);
        up_t = hits.t;
        for (float t : up_t) d_obj = std::min(d_obj, t);
      }
    }
    const float d_table = box.min.z();
    const float clearance = static_cast<float>(config_.contact_clearance_m);
    const float tol = static_cast<float>(config_.support_tolerance_m);
    float drop;
    if (d_table <= d_obj - clearance) {
      drop = d_table;
    } else {
      drop = d_obj - clearance;
    }
    // Contact points after the drop.
    std::vector<Vec2d> contacts;
    for (size_t i = 0; i < nv; ++i) {
      const bool on_table = verts[i].z() - drop <= tol;
      const bool on_object = down[i] - drop <= clearance + tol;
      if (on_table || on_object) contacts.emplace_back(verts[i].x(), verts[i].y());
    }
    for (size_t j = 0; j < up_t.size(); ++j) {
      if (up_t[j] - drop <= clearance + tol)
        contacts.emplace_back(up_origins[j].x(), up_origins[j].y());
    }
    const Vec3d com_W = T_start * object.center_of_mass_O;
    Vec2d nearest;
    const double sd = SignedDistanceToHull(ConvexHull2d(contacts), com_W.head<2>(), &nearest);
    if (sd > 0) return false;  // would topple

    // Exact surface-crossing check; lift in small steps if an edge crosses.
    SE3 T = T_start;
    T.t().z() -= drop;
    for (int lift = 0; lift < 10; ++lift, T.t().z() += 3e-4) {
      if (!scene_) break;
      const std::vector<Vec3f> v_final = TransformVertices(*object.mesh, T);
      Bounds3f region;
      for (const Vec3f& v : v_final) region.Extend(v);
      region = region.Padded(2e-3f);
      bool crosses = AnyEdgeCrosses(*scene_, v_final, edges, region);
      if (!crosses) {
        NGF_ASSIGN_OR_RETURN(auto single, geometry::RayScene::Build({{object.shape, T, 0}}));
        for (const Placed& o : placed_) {
          if (!o.box.Overlaps(region)) continue;
          if (AnyEdgeCrosses(*single, o.vertices_W, o.edges, region)) {
            crosses = true;
            break;
          }
        }
      }
      if (!crosses) {
        return Commit(object, edges, T);
      }
    }
    if (!scene_) return Commit(object, edges, T);
    return false;
  }

  absl::StatusOr<bool> Commit(const LibraryObject& object,
                              const std::vector<std::pair<uint32_t, uint32_t>>& edges,
                              const SE3& T) {
    Placed p;
    NGF_ASSIGN_OR_RETURN(p.object, library_.Get(object.info.id));
    p.T_W_O = T;
    p.vertices_W = TransformVertices(*object.mesh, T);
    for (const Vec3f& v : p.vertices_W) p.box.Extend(v);
    p.edges = edges;
    p.com_W = T * object.center_of_mass_O;
    placed_.push_back(std::move(p));
    std::vector<geometry::RayScene::Instance> inst;
    for (size_t i = 0; i < placed_.size(); ++i) {
      inst.push_back({placed_[i].object->shape, placed_[i].T_W_O, static_cast<uint32_t>(i)});
    }
    NGF_ASSIGN_OR_RETURN(scene_, geometry::RayScene::Build(std::move(inst)));
    return true;
  }

  const ObjectLibrary& library_;
  const SceneGeneratorConfig& config_;
  Rng rng_;
  std::vector<Placed> placed_;
  std::shared_ptr<const geometry::RayScene> scene_;
};

// min over the vertices of (Rf·v).z, with four independent minima (a single running minimum is
// one long dependency chain: at baseline x86-64, where the loop does not vectorise, that chain
// made this the hot loop of scene generation). Exact: a minimum does not round.
double LowestZ(const Eigen::Matrix3f& Rf, const std::vector<Vec3f>& verts) {
  const Eigen::RowVector3f r = Rf.row(2);
  float z[4] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
  size_t i = 0;
  for (; i + 4 <= verts.size(); i += 4) {
    for (int k = 0; k < 4; ++k) z[k] = std::min(z[k], r.dot(verts[i + k]));
  }
  for (; i < verts.size(); ++i) z[0] = std::min(z[0], r.dot(verts[i]));
  return std::min(std::min(z[0], z[1]), std::min(z[2], z[3]));
}

}  // namespace

Mat3d SettleOnPlane(const LibraryObject& object, const Mat3d& initial, double support_tolerance_m) {
  Mat3d R = initial;
  const auto& verts = object.mesh->vertices;
  std::vector<Vec2d> support;
  for (int it = 0; it < 400; ++it) {
    const Eigen::Matrix3f Rf = R.cast<float>();
    const double zmin = LowestZ(Rf, verts);
    support.clear();
    Vec3d lowest = Vec3d::Zero();
    for (const Vec3f& v : verts) {
      const Vec3f p = Rf * v;
      if (p.z() <= zmin + support_tolerance_m) {
        support.emplace_back(p.x(), p.y());
        lowest = p.cast<double>();
      }
    }
    const Vec3d com = R * object.center_of_mass_O;
    Vec2d nearest;
    const double sd = SignedDistanceToHull(ConvexHull2d(support), com.head<2>(), &nearest);
    if (sd <= 0) return R;
    // Tip about the horizontal axis through the nearest support point,
    // perpendicular to the direction from it to the centre of mass.
    const Vec2d u2 = (com.head<2>() - nearest).normalized();
    const Vec3d axis = Vec3d::UnitZ().cross(Vec3d(u2.x(), u2.y(), 0)).normalized();
    const double height = std::max(1e-3, com.z() - lowest.z());
    const double step = std::clamp(std::atan2(sd, height), 0.2 * M_PI / 180, 4.0 * M_PI / 180);
    R = Eigen::AngleAxisd(step, axis).toRotationMatrix() * R;
  }
  return R;
}

absl::StatusOr<ObjectSplit> SplitForScene(int scene_id) {
  if (scene_id < 0 || scene_id >= kNumGraspNetScenes) {
    return OutOfRange("scene id ", scene_id, " out of range [0, 189] (GraspNet-1Billion scenes)");
  }
  if (scene_id < 130) return ObjectSplit::kSeen;
  if (scene_id < 160) return ObjectSplit::kSimilar;
  return ObjectSplit::kNovel;
}

absl::StatusOr<std::string> ScenePartition(int scene_id) {
  NGF_RETURN_IF_ERROR(SplitForScene(scene_id).status());
  if (scene_id < 100) return std::string("train");
  if (scene_id < 130) return std::string("test_seen");
  if (scene_id < 160) return std::string("test_similar");
  return std::string("test_novel");
}

absl::StatusOr<SimScene> GenerateScene(const ObjectLibrary& library, int scene_id,
                                       ObjectSplit split, uint64_t seed,
                                       const SceneGeneratorConfig& config) {
  if (scene_id < 0 || scene_id >= 10000) {
    return OutOfRange("scene id ", scene_id, " out of range [0, 9999]");
  }
  if (config.min_objects < 1 || config.max_objects < config.min_objects) {
    return InvalidArgument("scene generator needs 1 <= min_objects <= max_objects, got ",
                           config.min_objects, " and ", config.max_objects);
  }
  if (!(config.area_size_m > 0)) {
    return InvalidArgument("scene generator area_size_m must be > 0, got ", config.area_size_m);
  }
  std::vector<int> ids = library.IdsInSplit(split);
  if (ids.empty()) return FailedPrecondition("object split '", SplitName(split), "' is empty");
  Rng rng(DeriveSeed(DeriveSeed(seed, static_cast<uint64_t>(scene_id)),
                     static_cast<uint64_t>(split) + 1));
  const int wanted = config.min_objects +
                     static_cast<int>(rng.UniformInt(config.max_objects - config.min_objects + 1));
  const int n = std::min<int>(wanted, ids.size());
  for (size_t i = 0; i + 1 < ids.size(); ++i) {  // Fisher–Yates: the order objects are tried in
    std::swap(ids[i], ids[i + rng.UniformInt(ids.size() - i)]);
  }
  // Objects that find no stable place are replaced by the next ones of the split.
  Generator gen(library, config, Rng(rng.NextU64()));
  for (size_t k = 0; k < ids.size() && gen.num_placed() < n; ++k) {
    NGF_ASSIGN_OR_RETURN(auto object, library.Get(ids[k]));
    NGF_RETURN_IF_ERROR(gen.Place(object).status());
  }
  SimScene scene;
  scene.scene_id = scene_id;
  scene.split = split;
  scene.seed = seed;
  scene.objects = gen.Result();
  return scene;
}

absl::StatusOr<SimScene> GenerateScene(const ObjectLibrary& library, int scene_id, uint64_t seed,
                                       const SceneGeneratorConfig& config) {
  NGF_ASSIGN_OR_RETURN(ObjectSplit split, SplitForScene(scene_id));
  return GenerateScene(library, scene_id, split, seed, config);
}

}  // namespace ngf::sim
