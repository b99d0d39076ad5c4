// Cluttered tabletop scenes: a pure function of (scene id, object split, seed).
//
// Procedure (all constants in SceneGeneratorConfig):
//  1. Draw n ∈ [5, 10] and shuffle the objects of the split; place them in that
//     order until n are placed (an object that finds no stable place after
//     max_attempts_per_object positions is replaced by the next one).
//  2. For each, settle a random orientation on a flat plane by quasi-static
//     tipping: while the centre of mass is outside the support polygon (convex
//     hull of the vertices within 1 mm of the lowest one), rotate about the
//     nearest support edge so that the centre of mass descends. This yields a
//     stable resting pose; a random yaw is then applied.
//  3. Choose the position of the centre of mass inside the 0.4 m × 0.4 m area
//     around the table centre — with probability cluster_probability next to
//     an already-placed object, so that piles and contacts form.
//  4. Drop along −z onto the table and the objects already placed: the fall
//     distance is the smallest of the new object's vertex rays down onto the
//     placed objects, the placed objects' vertex rays up onto the new object,
//     and the height above the table. Object–object contacts keep a clearance
//     of 0.2 mm so the surfaces never cross.
//  5. Accept if the object rests stably (centre of mass over the convex hull of
//     the contact points) and no edge of either surface crosses the other
//     (exact test with Embree segment queries); otherwise try another position.
// Scene ids: 0–99 train (seen objects), 100–129 test-seen, 130–159
// test-similar, 160–189 test-novel (GraspNet-1Billion's split).
#ifndef NGF_SIM_SCENE_GENERATOR_H_
#define NGF_SIM_SCENE_GENERATOR_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/se3.h"
#include "ngf/sim/object_library.h"

namespace ngf::sim {

inline constexpr int kNumGraspNetScenes = 190;

struct SceneObject {
  int object_id = -1;
  SE3 T_W_O;  // object model frame → world (table) frame
};

struct SimScene {
  int scene_id = 0;
  ObjectSplit split = ObjectSplit::kSeen;
  uint64_t seed = 0;
  std::vector<SceneObject> objects;
};

struct SceneGeneratorConfig {
  int min_objects = 5;
  int max_objects = 10;
  double area_size_m = 0.4;           // square, centred on the table origin
  double cluster_probability = 0.6;   // place next to an existing object
  double contact_clearance_m = 2e-4;  // gap kept at object–object contacts
  double support_tolerance_m = 1e-3;  // vertices this close to a support count as contacts
  int max_attempts_per_object = 40;
};

// The split of a GraspNet scene id (0–189); OutOfRange otherwise.
absl::StatusOr<ObjectSplit> SplitForScene(int scene_id);
// "train", "test_seen", "test_similar", "test_novel".
absl::StatusOr<std::string> ScenePartition(int scene_id);

// Generates scene `scene_id` (0 ≤ id < 10000) with objects of `split`.
absl::StatusOr<SimScene> GenerateScene(const ObjectLibrary& library, int scene_id,
                                       ObjectSplit split, uint64_t seed,
                                       const SceneGeneratorConfig& config = {});
// Same with the split of the GraspNet id (0–189).
absl::StatusOr<SimScene> GenerateScene(const ObjectLibrary& library, int scene_id,
                                       uint64_t seed = 0, const SceneGeneratorConfig& config = {});

// Orientation R_W_O in which `object` rests stably on a horizontal plane,
// reached by tipping from `initial`. Exposed for tests.
Mat3d SettleOnPlane(const LibraryObject& object, const Mat3d& initial,
                    double support_tolerance_m = 1e-3);

}  // namespace ngf::sim

#endif  // NGF_SIM_SCENE_GENERATOR_H_
