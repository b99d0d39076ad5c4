// The perception space: the 256 camera poses a simulated arm can take, on a
// quarter sphere above the table, looking at the workspace centre (GraspNet-
// 1Billion records 256 views "on a quarter sphere"; its exact trajectory is
// unpublished, so this layout is ngf's own).
//
// Layout (all PerceptionSpaceConfig fields):
//  - sphere radius 0.5 m around the look-at target (0, 0, 0.02) in W, so the
//    objects of the 0.4 m workspace are ≈ 0.35–0.55 m from the camera;
//  - 10 rings of constant elevation, 30° upward in steps of 0.1 rad (5 cm of
//    arc between rings);
//  - each ring spans azimuth [−90°, +90°] with a point count ∝ cos(elevation)
//    (≈ 3.3 cm apart along the ring), 256 poses in total;
//  - the order is one continuous trajectory: ring 0 left→right, ring 1
//    right→left, ... (boustrophedon).
// Every pose then has at least 3 others whose camera centre is 9–11 cm away and
// most have 5 or more — the ring the planner draws candidates from (tested).
// Cameras keep image "up" towards +z of the world.
#ifndef NGF_SIM_PERCEPTION_SPACE_H_
#define NGF_SIM_PERCEPTION_SPACE_H_

#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/se3.h"

namespace ngf::sim {

struct PerceptionSpaceConfig {
  int num_views = 256;
  double radius_m = 0.5;
  Vec3d target_W = Vec3d(0, 0, 0.02);
  double min_elevation_rad = 30.0 * M_PI / 180.0;
  double ring_step_rad = 0.1;
  int num_rings = 10;
  double azimuth_min_rad = -M_PI / 2;
  double azimuth_max_rad = M_PI / 2;
};

class PerceptionSpace {
 public:
  static absl::StatusOr<PerceptionSpace> Create(const PerceptionSpaceConfig& config = {});

  int size() const { return static_cast<int>(poses_.size()); }
  // Camera pose T_W_C of view `i` (OpenCV camera frame). Precondition: 0 ≤ i < size().
  const SE3& pose(int i) const { return poses_[i]; }
  const std::vector<SE3>& poses() const { return poses_; }
  absl::StatusOr<SE3> Pose(int i) const;  // checked
  int ring_of(int i) const { return ring_[i]; }
  // Views whose camera centre is within [min_m, max_m] of view i's, nearest first.
  std::vector<int> Neighbors(int i, double min_m = 0.09, double max_m = 0.11) const;
  // A random walk of `steps` moves from `start` on the 9–11 cm ring (the
  // paper's random-policy trajectory): each move goes to a uniformly chosen
  // ring neighbour not yet visited, or any ring neighbour when all were.
  // Returns start followed by the steps. OutOfRange for a bad start.
  absl::StatusOr<std::vector<int>> RandomWalk(int start, int steps, uint64_t seed) const;
  const PerceptionSpaceConfig& config() const { return config_; }

 private:
  PerceptionSpaceConfig config_;
  std::vector<SE3> poses_;
  std::vector<int> ring_;
};

}  // namespace ngf::sim

#endif  // NGF_SIM_PERCEPTION_SPACE_H_
