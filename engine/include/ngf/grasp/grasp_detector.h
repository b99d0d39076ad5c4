// Grasp synthesis on a reconstructed scene mesh (paper §3.4, DESIGN §3 Detect): for each seed
// point (grasp_seeds.h), the best collision-free antipodal parallel-jaw grasp, then pose NMS.
//
// Candidates per seed p with outward unit normal n, in the GraspNet label convention
// (approach_views.h, grasp.h): the template views v of the 300 whose angle to n is at most
// approach_cone_deg (approach x = −v points into the surface), × 12 in-plane angles × 4 depths;
// the grasp point is t = p, R = ViewpointToMatrix(−v, angle), the fingertip centre t + depth·x.
// The grid is searched coarse to fine: every (view, angle) pair at depth GraspDepth(
// coarse_depth_index) first, then the other depths of the refine_pairs best-scoring pairs
// (coarse_depth_index = −1 evaluates every depth of every pair). For each candidate, in order:
//  1. the jaws close along y from max_width_m onto the mesh (antipodal.h CloseJaws): no contact
//     on either side, or a contact width + width_margin_m above max_width_m, rejects it;
//  2. the required friction µ* of the two contacts (RequiredFriction): above max_friction
//     rejects it;
//  3. quality q = 1 − µ*/max_friction, score = q · ((1 − graspness_weight) + graspness_weight · g)
//     with g the seed's graspness; the best max_collision_checks are then re-scored with µ* the
//     worst over three parallel closing lines robust_offset_m apart along the height axis;
//  4. collision, checked for the best-scoring candidates of the seed until one passes: the
//     gripper of gripper.h at the grasp's width (fingers, palm) plus an approach corridor of
//     approach_corridor_m behind the palm must contain no collision point of the mesh (area
//     samples every collision_spacing_m, those at or below table_clearance_m above the table
//     excluded), and no corner of those boxes may lie below z = table_clearance_m in W (the
//     table, as in the scene labels).
// The first candidate that passes is the seed's grasp; a seed without one gives none. The grasps
// of all seeds then go through PoseNms (graspnetAPI's 3 cm / 30°), sorted by score.
//
// Frames: the mesh, the seeds and the grasps are in the table frame W (z up, table top z = 0).
// Lengths in metres. Thread safety: a GraspDetector is immutable after Create; Detect may be
// called from several threads at once (it parallelises over seeds with TBB).
#ifndef NGF_GRASP_GRASP_DETECTOR_H_
#define NGF_GRASP_GRASP_DETECTOR_H_

#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/grasp/grasp.h"
#include "ngf/grasp/grasp_seeds.h"
#include "ngf/grasp/nms.h"

namespace ngf::grasp {

struct GraspDetectorConfig {
  double approach_cone_deg = 30.0;      // half-angle of the approach cone around the normal
  double max_width_m = 0.10;            // jaw opening the jaws close from; widest grasp
  double width_margin_m = 0.01;         // added to the contact distance (as the labels do)
  bool smooth_contact_normals = false;  // contact normals from vertex normals (CloseJaws)
  // > 0: the kept candidates are re-scored with the worst µ* of the closing line and of the
  // lines this far above and below it along the height axis (the finger pads, not one line);
  // 3 mm chosen on validation scenes (+3.8 AP there, +3.9 on the report scenes).
  double robust_offset_m = 0.003;
  double max_friction = 1.2;           // µ* above this rejects (graspnetAPI's largest µ)
  double graspness_weight = 0.5;       // share of the score from the seed's graspness
  double collision_spacing_m = 0.004;  // spacing of the mesh's collision points
  double approach_corridor_m = 0.05;   // swept volume behind the palm that must be free
  double table_clearance_m = 0.003;    // gripper boxes must stay this far above z = 0
  int coarse_depth_index = 1;          // depth of the coarse pass (0.02 m); −1: no coarse pass
  int refine_pairs = 16;               // (view, angle) pairs refined over the other depths
  int max_collision_checks = 32;       // per seed, best candidates checked for collision
  NmsOptions nms;                      // pose NMS of the seeds' grasps
  bool apply_nms = true;

  // InvalidArgument naming the field for a non-finite or out-of-range value.
  absl::Status Validate() const;
};

// Where Detect spent its time, and how many candidates each stage saw.
struct DetectStats {
  int seeds = 0;
  long candidates = 0;        // (view, angle, depth) combinations evaluated
  long antipodal = 0;         // with contacts, width and friction within limits
  long collision_checks = 0;  // candidates checked for collision
  int grasps_before_nms = 0;
  int grasps = 0;
  double candidates_ms = 0;  // jaw closing + friction (ray casting)
  double collision_ms = 0;   // collision checks
  double nms_ms = 0;
  double total_ms = 0;
};

class GraspDetector {
 public:
  // Builds the ray scene (unless `rays` is given: the ray scene of this very mesh) and the
  // collision points of `mesh_W`. InvalidArgument for an invalid config or an empty mesh.
  static absl::StatusOr<std::unique_ptr<GraspDetector>> Create(
      std::shared_ptr<const TriangleMesh> mesh_W, const GraspDetectorConfig& config = {},
      std::shared_ptr<const geometry::RayScene> rays = nullptr);
  ~GraspDetector();

  // The grasps of `seeds` (in W), sorted by score, highest first. No seeds give an empty group.
  GraspGroup Detect(absl::Span<const GraspSeed> seeds, DetectStats* stats = nullptr) const;

  // The best grasp of one seed, or false when none passes (no NMS).
  bool DetectAtSeed(const GraspSeed& seed, Grasp* grasp) const;

  // True when `grasp` (in W) at its width collides with the mesh's collision points or the table
  // under this config's gripper volume (step 4 above).
  bool Collides(const Grasp& grasp) const;

  const GraspDetectorConfig& config() const { return config_; }
  size_t num_collision_points() const;

 private:
  struct Impl;
  GraspDetector(const GraspDetectorConfig& config, std::unique_ptr<Impl> impl);
  GraspDetectorConfig config_;
  std::unique_ptr<Impl> impl_;
};

// The whole detection of paper §3.4 on one mesh: seeds (SampleGraspSeeds on the mesh's
// `graspness` vertex scalar), the detector built on the mesh, Detect.
struct DetectionConfig {
  GraspSeedConfig seeds;
  GraspDetectorConfig detector;
  absl::Status Validate() const;
};

struct DetectionStats {
  double seeds_ms = 0;  // threshold + farthest-point sampling
  double build_ms = 0;  // the detector's ray scene and collision points
  DetectStats detect;
  double total_ms = 0;
};

// Grasps in the mesh's frame (W), sorted by score. No vertex at or above the threshold gives an
// empty group. `rays`: the mesh's ray scene when the caller has one (GraspDetector::Create).
// The errors of SampleGraspSeeds and GraspDetector::Create.
absl::StatusOr<GraspGroup> DetectGrasps(std::shared_ptr<const TriangleMesh> mesh_W,
                                        const DetectionConfig& config = {},
                                        DetectionStats* stats = nullptr,
                                        std::shared_ptr<const geometry::RayScene> rays = nullptr);

}  // namespace ngf::grasp

#endif  // NGF_GRASP_GRASP_DETECTOR_H_
