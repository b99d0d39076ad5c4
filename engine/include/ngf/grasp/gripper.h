// The parallel-jaw gripper of the graspnetAPI evaluation collision/empty check
// (reference/graspnet.md §2.4 and §4 step 5; DESIGN §1 "Gripper geometry").
//
// Gripper frame G (origin at the grasp point t, axes = columns of Grasp::R):
// x = approach, y = closing, z = height. With w = grasp width and d = grasp
// depth, the regions are (all inequalities strict unless marked ≤):
//   left finger : |z| < h/2, −b < x < d,      −(w/2 + f) < y < −w/2
//   right finger: |z| < h/2, −b < x < d,       w/2 < y < w/2 + f
//   palm        : |z| < h/2, −(b + f) < x < −b, |y| < w/2 + f
//   inner       : |z| < h/2, −b < x < d,      −w/2 ≤ y ≤ w/2
// with h = kGripperHeightM (0.02; the grasp's own `height` is ignored, as in
// the evaluator), b = kGripperDepthBaseM (0.02), f = kFingerWidthM (0.01; also
// the palm thickness, so the palm spans −0.03 < x < −0.02). The four regions are
// disjoint. There is no approach-corridor region (the evaluator has none).
//
// All lengths in metres. Functions are pure and thread-safe.
#ifndef NGF_GRASP_GRIPPER_H_
#define NGF_GRASP_GRIPPER_H_

#include <cstddef>
#include <optional>

#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/core/types.h"
#include "ngf/grasp/grasp.h"

namespace ngf::grasp {

inline constexpr double kGripperHeightM = 0.02;
inline constexpr double kFingerWidthM = 0.01;
inline constexpr double kGripperDepthBaseM = 0.02;
inline constexpr double kPalmThicknessM = kFingerWidthM;
// Fewer inner points than this make a grasp "empty" in the evaluator.
inline constexpr int kMinInnerPoints = 10;

enum class GripperRegion { kNone, kLeftFinger, kRightFinger, kPalm, kInner };
const char* GripperRegionName(GripperRegion region);  // "none", "left_finger", ...

// An axis-aligned box in the gripper frame. Membership is strict (min < p < max)
// on every axis, except that InnerBox() is closed on y (see file comment).
struct GripperBox {
  Vec3d min = Vec3d::Zero();
  Vec3d max = Vec3d::Zero();
  bool closed_y = false;  // y bounds inclusive
  bool Contains(const Vec3d& p_G) const;
};

// The boxes for jaw opening `width` and grasp depth `depth` (metres).
GripperBox LeftFingerBox(double width, double depth);
GripperBox RightFingerBox(double width, double depth);
GripperBox PalmBox(double width);
GripperBox InnerBox(double width, double depth);
// Smallest box containing all four regions (closed), in the gripper frame.
Bounds3d GripperBoundsInGripperFrame(double width, double depth);

// Region of a point given in the gripper frame. Evaluates exactly the
// inequalities of graspnetAPI's collision_detection.
GripperRegion ClassifyGripperPoint(const Vec3d& p_G, double width, double depth);

struct GripperCheckOptions {
  // Skip points outside the world-frame bounding box of the gripper before the
  // exact test (conservative: never changes the result).
  bool bbox_prefilter = true;
  // Stop at the first colliding point (num_inner_points is then a lower bound).
  bool stop_at_first_collision = false;
};

struct GripperCheckResult {
  bool collides = false;      // some point is in a finger or the palm
  int num_inner_points = 0;   // points in the inner closing region
  int num_finger_points = 0;  // points in either finger
  int num_palm_points = 0;
  // True when the evaluator would score the grasp −1: collides, or fewer than
  // kMinInnerPoints inner points.
  bool collides_or_empty() const { return collides || num_inner_points < kMinInnerPoints; }
};

// Checks one grasp (R, t, width, depth; frame F) against points given in the
// same frame F: each point is mapped into the gripper frame as q = Rᵀ(p − t) and
// classified with ClassifyGripperPoint. Non-finite points never count. R must
// be a rotation (a validated grasp) for the bounding-box prefilter to be exact.
GripperCheckResult CheckGripperPoints(const Grasp& grasp, absl::Span<const Vec3f> points_F,
                                      const GripperCheckOptions& options = {});
GripperCheckResult CheckGripperPoints(const Grasp& grasp, absl::Span<const Vec3d> points_F,
                                      const GripperCheckOptions& options = {});

struct GripperMeshOptions {
  bool include_inner = false;  // also emit the inner closing region box
  std::optional<Rgb8> color;   // per-vertex colour for every box when set
};

// Closed box meshes (8 vertices, 12 outward-facing triangles each) of the left
// finger, right finger and palm (and optionally the inner region), with the
// same extents as the collision boxes, in the gripper frame.
TriangleMesh GripperMeshInGripperFrame(double width, double depth,
                                       const GripperMeshOptions& options = {});
// The same mesh placed at the grasp (v_F = R·v_G + t), in the grasp's frame F.
// R must be a rotation (a reflection would turn the faces inside out).
TriangleMesh GripperMesh(const Grasp& grasp, const GripperMeshOptions& options = {});
// All grasps of `grasps` merged into one mesh (for export), at most `max_grasps`.
TriangleMesh GripperMeshes(const GraspGroup& grasps, size_t max_grasps = 1000,
                           const GripperMeshOptions& options = {});

}  // namespace ngf::grasp

#endif  // NGF_GRASP_GRIPPER_H_
