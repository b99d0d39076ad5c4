// Pose non-maximum suppression of grasps with the semantics of graspnms
// (`grasp_nms.nms_grasp`, used by graspnetAPI GraspGroup.nms and the evaluator;
// reference/graspnet.md §4 step 2):
//   1. order the grasps by score, highest first: with TieOrder::kStable
//      equal scores keep their input order (NaN scores last); with
//      kGraspNms ties are ordered as graspnms orders them (std::sort of
//      (index, score) records by score, unstable: for more than 16 grasps
//      equal scores come out in libstdc++ introsort's order, which this
//      reproduces by running the same sort);
//   2. walk that order; each grasp not yet suppressed is kept and suppresses
//      every later, not yet suppressed grasp j with
//        TranslationDistance(t_i, t_j) < translation_thresh_m   AND
//        RotationDistance(R_i, R_j)    < rotation_thresh_rad.
// Class-agnostic (object_id ignored); width, height and depth are ignored.
// Grasps with non-finite translations or rotations never suppress and are
// never suppressed (every comparison with NaN is false).
//
// PoseNms uses a uniform hash grid on translations (cell = translation
// threshold), so each kept grasp is compared only with candidates in the 27
// neighbouring cells; PoseNmsBruteForce is the O(n²) reference. Both evaluate the
// same distance functions and return identical results.
//
// Thread safety: pure functions.
#ifndef NGF_GRASP_NMS_H_
#define NGF_GRASP_NMS_H_

#include <cstddef>
#include <vector>

#include "ngf/core/types.h"
#include "ngf/grasp/grasp.h"

namespace ngf::grasp {

enum class TieOrder { kStable, kGraspNms };

struct NmsOptions {
  double translation_thresh_m = 0.03;
  double rotation_thresh_rad = 30.0 / 180.0 * 3.14159265358979323846;
  TieOrder tie_order = TieOrder::kStable;
};

// graspnms's score order (argsort_grasp): indices sorted by score, highest
// first, with std::sort on (index, score) records. Scores must not be NaN.
std::vector<size_t> GraspNmsScoreOrder(const GraspGroup& grasps);

// Euclidean distance ‖a − b‖ (m).
double TranslationDistance(const Vec3d& a, const Vec3d& b);
// Geodesic angle between rotations (rad, in [0, π]):
// arccos(clamp((trace(A·Bᵀ) − 1)/2, −1, 1)).
double RotationDistance(const Mat3d& A, const Mat3d& B);

// Indices (into `grasps`) of the kept grasps, in score order (highest first).
std::vector<size_t> PoseNmsIndices(const GraspGroup& grasps, const NmsOptions& options = {});
std::vector<size_t> PoseNmsIndicesBruteForce(const GraspGroup& grasps,
                                             const NmsOptions& options = {});

// The kept grasps, sorted by score (highest first).
GraspGroup PoseNms(const GraspGroup& grasps, const NmsOptions& options = {});
GraspGroup PoseNmsBruteForce(const GraspGroup& grasps, const NmsOptions& options = {});

}  // namespace ngf::grasp

#endif  // NGF_GRASP_NMS_H_
