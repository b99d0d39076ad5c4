// Candidate next views for the planner (DESIGN §3 PlanNext; reference
// activengf_eslam.md §4): camera poses T_W_C (OpenCV camera frame, metres,
// W = table frame) the policy scores.
//
// Three generators:
//  - RingCandidates: from a fixed pose set (GraspNet's 256 camera poses, the
//    simulated perception space), the unvisited poses whose camera centre is
//    at |d − step_m| < tolerance_m from the current camera centre (the
//    released ActiveNGF code's 9–11 cm ring, strict), ascending by index.
//    The current pose counts as visited.
//  - CapCandidates: for a real robot without a pose set: `count` poses on the
//    sphere of radius |current − center| around the workspace centre, each a
//    chord step_m from the current camera centre (a circle around the current
//    viewing axis), looking at the centre with the image x axis horizontal;
//    those below min_elevation_rad above the centre or outside the optional
//    reachability box (camera centres) are dropped.
//  - an explicit list from the caller (ValidateCandidates checks it).
// Zero candidates is a valid answer (a walk at the edge of its pose set); the
// policies handle it.
//
// Thread safety: pure functions.
#ifndef NGF_PLANNING_CANDIDATES_H_
#define NGF_PLANNING_CANDIDATES_H_

#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/se3.h"

namespace ngf::planning {

struct CandidateView {
  SE3 T_W_C;
  int view_index = -1;  // index into the generator's pose set; −1 for cap and explicit poses
};

struct RingOptions {
  double step_m = 0.10;
  double tolerance_m = 0.01;
};
// InvalidArgument for a non-finite or non-positive step or tolerance, a
// non-finite current pose, or a visited index outside `poses`.
absl::StatusOr<std::vector<CandidateView>> RingCandidates(absl::Span<const SE3> poses,
                                                          const SE3& current,
                                                          absl::Span<const int> visited,
                                                          const RingOptions& options = {});

struct CapOptions {
  Vec3d center_W = Vec3d(0, 0, 0.02);  // the workspace centre the cameras look at
  double step_m = 0.10;                // chord from the current camera centre
  int count = 16;
  double min_elevation_rad = 0.0;                            // above the centre's horizontal plane
  std::optional<Bounds3d> reachable_centers = std::nullopt;  // camera centres outside are dropped
};
// InvalidArgument naming the field for a bad option (count in [0, 4096], step
// finite, > 0 and ≤ the sphere's diameter), a current camera at the centre,
// or a non-finite pose.
absl::StatusOr<std::vector<CandidateView>> CapCandidates(const SE3& current,
                                                         const CapOptions& options = {});

// InvalidArgument naming the candidate for a pose that is not finite or not rigid.
absl::Status ValidateCandidates(absl::Span<const CandidateView> candidates);

}  // namespace ngf::planning

#endif  // NGF_PLANNING_CANDIDATES_H_
