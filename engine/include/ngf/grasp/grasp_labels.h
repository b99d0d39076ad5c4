// Object-level grasp labels (the GraspNet-1Billion grasp_label grid) and the
// per-scene collision labels, computed with Embree on the object meshes.
//
// Object labels, in the object frame O (reference/graspnet.md §2.3):
//  - grasp points spread uniformly over the surface: area-uniform samples
//    thinned on a `point_spacing_m` voxel grid (one per voxel), at most
//    `max_points` (random subset, seeded);
//  - for every point p, approach view v (300 Fibonacci views, approach
//    x = −view), in-plane angle a (12 × 15°) and depth d (0.01…0.04 m):
//    R = ViewpointToMatrix(−view_v, angle_a), fingertip centre c = p + d·x,
//    the jaws close along y = R.col(1) from a full opening of
//    `max_width_m`; width = contact distance + `width_margin_m`, invalid when
//    it exceeds max_width_m or a jaw finds no contact; µ = the smallest of
//    {0.1, …, 1.0} passing the two-contact test (antipodal.h), else invalid;
//  - self-collision: the gripper at that width — the evaluation fingers and
//    palm (gripper.h) plus an approach corridor of `approach_corridor_m` behind
//    the palm with the palm's cross-section — contains a collision point of the
//    object itself (surface samples at `collision_spacing_m`). Evaluated only
//    for grasps with a valid µ; others are stored as colliding.
// Encoding: one byte per grasp: bits 0–3 = µ·10 (0 = invalid), bit 4 =
// self-collision; one byte width in mm. Flat grasp index =
// point·14400 + FlatLabelIndex(view, angle, depth).
//
// Scene collision labels (not published by GraspNet, graspnetAPI #42; ngf's
// choice, documented here and in docs/GRASP_LABELS.md): a grasp of object i,
// posed by T_W_Oi, collides when the same gripper volume (fingers, palm,
// corridor) contains a collision point of any other object, or any corner of
// those boxes lies below the table top z = 0 within the table
// (x, y ∈ [−0.5, 0.5]). Only grasps with a valid µ and no self-collision are
// checked; the rest are marked colliding.
#ifndef NGF_GRASP_GRASP_LABELS_H_
#define NGF_GRASP_GRASP_LABELS_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/se3.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/grasp/antipodal.h"
#include "ngf/grasp/approach_views.h"

namespace ngf::grasp {

struct GraspLabelParams {
  double point_spacing_m = 0.005;
  int max_points = 1000;
  double collision_spacing_m = 0.004;
  double max_width_m = 0.10;
  double width_margin_m = 0.01;
  double approach_corridor_m = 0.05;
  uint64_t seed = 0;
  // Stable 64-bit hash of every field (part of the cache key).
  uint64_t Hash() const;
};

// Packed label of one grasp.
struct GraspLabel {
  uint8_t code = 0;      // bits 0–3: µ·10 (0 invalid); bit 4: self-collision
  uint8_t width_mm = 0;  // width including the margin
  int mu_tenths() const { return code & 0x0F; }
  double mu() const { return (code & 0x0F) * 0.1; }
  bool valid() const { return (code & 0x0F) != 0; }
  bool self_collision() const { return (code & 0x10) != 0; }
  double width_m() const { return width_mm * 1e-3; }
};

struct ObjectGraspLabels {
  uint64_t mesh_hash = 0;
  uint64_t params_hash = 0;
  GraspLabelParams params;
  std::vector<Vec3f> points;            // grasp points, object frame
  std::vector<Vec3f> normals;           // outward surface normals at the points
  std::vector<GraspLabel> labels;       // points.size() × kNumGraspsPerPoint
  std::vector<Vec3f> collision_points;  // object frame, for collision checks

  size_t num_points() const { return points.size(); }
  const GraspLabel& label(size_t point, int flat) const {
    return labels[point * kNumGraspsPerPoint + flat];
  }
};

// FNV-1a 64 over vertex coordinates and face indices.
uint64_t MeshHash(const TriangleMesh& mesh);

// Computes the labels (TBB-parallel over points). `progress`, if set, is
// called with (points done, total) from the calling thread's work.
absl::StatusOr<ObjectGraspLabels> ComputeObjectGraspLabels(
    const TriangleMesh& mesh, const GraspLabelParams& params = {},
    const std::function<void(size_t, size_t)>& progress = nullptr);

// Versioned binary cache files ("NGFGL" magic, format version, hashes, arrays).
absl::Status SaveObjectGraspLabels(const std::string& path, const ObjectGraspLabels& labels);
absl::StatusOr<ObjectGraspLabels> LoadObjectGraspLabels(const std::string& path);
// The same from the bytes of such a file; `name` stands for the file in errors.
absl::StatusOr<ObjectGraspLabels> ParseObjectGraspLabels(std::string_view data,
                                                         const std::string& name);

// Loads `dir`/<name>_<mesh hash>_<params hash>.ngl or computes and writes it.
absl::StatusOr<std::shared_ptr<const ObjectGraspLabels>> LoadOrComputeObjectGraspLabels(
    const std::string& cache_dir, const std::string& name, const TriangleMesh& mesh,
    const GraspLabelParams& params = {},
    const std::function<void(size_t, size_t)>& progress = nullptr);

// One object of a scene for collision labelling.
struct PosedLabels {
  std::shared_ptr<const ObjectGraspLabels> labels;
  SE3 T_W_O;
};

// Per object, one bit per grasp: 1 = the grasp collides in the scene (or was
// not checked because it is invalid or self-colliding).
struct SceneCollisionLabels {
  uint64_t scene_hash = 0;
  std::vector<std::vector<uint64_t>> bits;  // [object][grasp / 64]
  bool collides(size_t object, size_t flat_grasp) const {
    return (bits[object][flat_grasp >> 6] >> (flat_grasp & 63)) & 1;
  }
};

uint64_t SceneHash(const std::vector<PosedLabels>& objects);
SceneCollisionLabels ComputeSceneCollisionLabels(const std::vector<PosedLabels>& objects,
                                                 double approach_corridor_m = 0.05);
absl::Status SaveSceneCollisionLabels(const std::string& path, const SceneCollisionLabels& c);
absl::StatusOr<SceneCollisionLabels> LoadSceneCollisionLabels(const std::string& path);
absl::StatusOr<SceneCollisionLabels> ParseSceneCollisionLabels(std::string_view data,
                                                               const std::string& name);

// True when grasp (point, flat) of object `object` has 0 < µ ≤ mu_max, no
// self-collision and no scene collision: the feasibility of paper Eq. 1.
inline bool Feasible(const ObjectGraspLabels& l, const SceneCollisionLabels& c, size_t object,
                     size_t point, int flat, double mu_max) {
  const GraspLabel& g = l.label(point, flat);
  return g.valid() && !g.self_collision() && g.mu() <= mu_max + 1e-9 &&
         !c.collides(object, point * kNumGraspsPerPoint + flat);
}

}  // namespace ngf::grasp

#endif  // NGF_GRASP_GRASP_LABELS_H_
