// The GraspNet-1Billion grasp label grid (reference/graspnet.md §2.2–2.3):
// 300 Fibonacci approach views × 12 in-plane angles × 4 depths per grasp point,
// and the view → rotation conversion of graspnetAPI.
//
// Views are unit vectors on the sphere (dimensionless). A label grasp at a
// point with template view v, angle index a and depth index d has, in the
// object frame, R = ViewpointToMatrix(−v, InPlaneAngle(a)) and depth
// GraspDepth(d). Flat label indices follow the (V, A, D) C order of the label
// arrays (Np, 300, 12, 4): flat = (view·12 + angle)·4 + depth.
//
// Thread safety: all functions are pure; TemplateViews() is initialised once
// (thread-safe static) and read-only afterwards.
#ifndef NGF_GRASP_APPROACH_VIEWS_H_
#define NGF_GRASP_APPROACH_VIEWS_H_

#include <vector>

#include "absl/types/span.h"
#include "ngf/core/types.h"

namespace ngf::grasp {

inline constexpr int kNumApproachViews = 300;
inline constexpr int kNumInPlaneAngles = 12;
inline constexpr int kNumGraspDepths = 4;
inline constexpr int kNumGraspsPerView = kNumInPlaneAngles * kNumGraspDepths;     // 48
inline constexpr int kNumGraspsPerPoint = kNumApproachViews * kNumGraspsPerView;  // 14400
inline constexpr double kInPlaneAngleStepRad = 3.14159265358979323846 / kNumInPlaneAngles;
inline constexpr double kGraspDepthStepM = 0.01;

// `n` Fibonacci-sphere points exactly as graspnetAPI generate_views (φ = (√5−1)/2,
// unit radius, zero centre): z_i = (2i+1)/n − 1, x_i = √(1−z_i²)·cos(2πiφ),
// y_i = √(1−z_i²)·sin(2πiφ), i = 0..n−1. Computed in double (graspnetAPI uses
// float32, so its values differ by ≲1e-6). n ≤ 0 gives an empty list.
std::vector<Vec3d> GenerateApproachViews(int n = kNumApproachViews);
// The 300 template views (GenerateApproachViews(300)), computed once.
const std::vector<Vec3d>& TemplateViews();

// graspnetAPI viewpoint_params_to_matrix: x = normalize(towards);
// y = normalize([−x_y, x_x, 0]), or [0, 1, 0] when that is exactly zero;
// z = x × y; returns [x y z]·Rx(angle_rad), Rx = rotation about the local x
// (approach) axis. The result is a rotation (orthonormal, det +1) with first
// column x. `towards` must be finite and non-zero (a zero vector gives NaN).
Mat3d ViewpointToMatrix(const Vec3d& towards, double angle_rad);

// In-plane angle of index a: a·π/12 (rad), a in [0, 12).
inline double InPlaneAngle(int angle_index) { return angle_index * kInPlaneAngleStepRad; }
// Depth of index d: (d+1)·0.01 m, d in [0, 4).
inline double GraspDepth(int depth_index) { return (depth_index + 1) * kGraspDepthStepM; }

struct LabelIndex {
  int view = 0;   // [0, 300)
  int angle = 0;  // [0, 12)
  int depth = 0;  // [0, 4)
  friend bool operator==(const LabelIndex&, const LabelIndex&) = default;
};

// (view, angle, depth) → flat index in [0, 14400); arguments must be in range.
inline int FlatLabelIndex(int view, int angle, int depth) {
  return (view * kNumInPlaneAngles + angle) * kNumGraspDepths + depth;
}
inline int FlatLabelIndex(const LabelIndex& idx) {
  return FlatLabelIndex(idx.view, idx.angle, idx.depth);
}
// Inverse of FlatLabelIndex; `flat` must be in [0, 14400).
inline LabelIndex UnflattenLabelIndex(int flat) {
  LabelIndex idx;
  idx.depth = flat % kNumGraspDepths;
  idx.angle = (flat / kNumGraspDepths) % kNumInPlaneAngles;
  idx.view = flat / kNumGraspsPerView;
  return idx;
}

// Index of the template view nearest to `direction` (largest dot product, i.e.
// smallest angle / Euclidean distance between unit vectors; the first index
// wins ties). `direction` need not be unit length; a zero or non-finite vector
// returns 0.
int NearestTemplateView(const Vec3d& direction);
// Same against an arbitrary view list; returns −1 when `views` is empty.
int NearestView(absl::Span<const Vec3d> views, const Vec3d& direction);

}  // namespace ngf::grasp

#endif  // NGF_GRASP_APPROACH_VIEWS_H_
