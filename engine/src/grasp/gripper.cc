#include "ngf/grasp/gripper.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace ngf::grasp {
namespace {

constexpr double kHalfHeight = kGripperHeightM / 2;

// Shared body of the float/double point checks.
template <typename Point>
GripperCheckResult CheckPointsImpl(const Grasp& grasp, absl::Span<const Point> points,
                                   const GripperCheckOptions& options) {
  GripperCheckResult result;
  const double w = grasp.width;
  const double d = grasp.depth;
  const Mat3d Rt = grasp.R.transpose();
  const Vec3d t = grasp.t;

  // World-frame (frame F) box of the gripper, padded against rounding.
  Vec3d lo = Vec3d::Constant(-std::numeric_limits<double>::infinity());
  Vec3d hi = Vec3d::Constant(std::numeric_limits<double>::infinity());
  if (options.bbox_prefilter) {
    const Bounds3d box_G = GripperBoundsInGripperFrame(w, d);
    lo = Vec3d::Constant(std::numeric_limits<double>::infinity());
    hi = -lo;
    for (int k = 0; k < 8; ++k) {
      const Vec3d c((k & 1) ? box_G.max.x() : box_G.min.x(),
                    (k & 2) ? box_G.max.y() : box_G.min.y(),
                    (k & 4) ? box_G.max.z() : box_G.min.z());
      const Vec3d c_F = grasp.R * c + t;
      lo = lo.cwiseMin(c_F);
      hi = hi.cwiseMax(c_F);
    }
    const double pad = 1e-9 + 1e-12 * t.cwiseAbs().maxCoeff();
    lo.array() -= pad;
    hi.array() += pad;
  }

  for (const Point& pt : points) {
    const Vec3d p = pt.template cast<double>();
    if (p.x() < lo.x() || p.x() > hi.x() || p.y() < lo.y() || p.y() > hi.y() || p.z() < lo.z() ||
        p.z() > hi.z()) {
      continue;
    }
    const Vec3d q = Rt * (p - t);
    switch (ClassifyGripperPoint(q, w, d)) {
      case GripperRegion::kNone:
        break;
      case GripperRegion::kInner:
        ++result.num_inner_points;
        break;
      case GripperRegion::kLeftFinger:
      case GripperRegion::kRightFinger:
        ++result.num_finger_points;
        result.collides = true;
        break;
      case GripperRegion::kPalm:
        ++result.num_palm_points;
        result.collides = true;
        break;
    }
    if (result.collides && options.stop_at_first_collision) break;
  }
  return result;
}

// Appends a closed box (CCW faces seen from outside) to `mesh`; `place` maps
// gripper-frame corners into the mesh frame.
template <typename Place>
void AppendBox(const Vec3d& lo, const Vec3d& hi, const std::optional<Rgb8>& color,
               const Place& place, TriangleMesh* mesh) {
  auto corner = [&](int k) {
    return Vec3d((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
  };
  const uint32_t base = static_cast<uint32_t>(mesh->vertices.size());
  for (int k = 0; k < 8; ++k) {
    const Vec3d c_out = place(corner(k));
    mesh->vertices.push_back(c_out.template cast<float>());
    if (color) mesh->colors.push_back(*color);
  }
  // Each face: 4 corner ids (bits x=1, y=2, z=4) in cyclic order, outward axis.
  struct Face {
    std::array<int, 4> v;
    int axis;
    int sign;
  };
  static constexpr std::array<Face, 6> kFaces = {{
      {{0, 2, 6, 4}, 0, -1},
      {{1, 3, 7, 5}, 0, +1},
      {{0, 1, 5, 4}, 1, -1},
      {{2, 3, 7, 6}, 1, +1},
      {{0, 1, 3, 2}, 2, -1},
      {{4, 5, 7, 6}, 2, +1},
  }};
  for (const Face& f : kFaces) {
    std::array<int, 4> v = f.v;
    // Orient in the gripper frame (a rigid `place` preserves orientation).
    const Vec3d n = (corner(v[1]) - corner(v[0])).cross(corner(v[2]) - corner(v[0]));
    if (n[f.axis] * f.sign < 0) std::reverse(v.begin(), v.end());
    mesh->faces.push_back({base + v[0], base + v[1], base + v[2]});
    mesh->faces.push_back({base + v[0], base + v[2], base + v[3]});
  }
}

template <typename Place>
void AppendGripper(double width, double depth, const GripperMeshOptions& options,
                   const Place& place, TriangleMesh* mesh) {
  const GripperBox boxes[3] = {LeftFingerBox(width, depth), RightFingerBox(width, depth),
                               PalmBox(width)};
  for (const GripperBox& b : boxes) AppendBox(b.min, b.max, options.color, place, mesh);
  if (options.include_inner) {
    const GripperBox inner = InnerBox(width, depth);
    AppendBox(inner.min, inner.max, options.color, place, mesh);
  }
}

}  // namespace

const char* GripperRegionName(GripperRegion region) {
  switch (region) {
    case GripperRegion::kNone:
      return "none";
    case GripperRegion::kLeftFinger:
      return "left_finger";
    case GripperRegion::kRightFinger:
      return "right_finger";
    case GripperRegion::kPalm:
      return "palm";
    case GripperRegion::kInner:
      return "inner";
  }
  return "unknown";
}

bool GripperBox::Contains(const Vec3d& p) const {
  const bool x_in = p.x() > min.x() && p.x() < max.x();
  const bool z_in = p.z() > min.z() && p.z() < max.z();
  const bool y_in =
      closed_y ? (p.y() >= min.y() && p.y() <= max.y()) : (p.y() > min.y() && p.y() < max.y());
  return x_in && y_in && z_in;
}

GripperBox LeftFingerBox(double width, double depth) {
  return {Vec3d(-kGripperDepthBaseM, -(width / 2 + kFingerWidthM), -kHalfHeight),
          Vec3d(depth, -width / 2, kHalfHeight), false};
}

GripperBox RightFingerBox(double width, double depth) {
  return {Vec3d(-kGripperDepthBaseM, width / 2, -kHalfHeight),
          Vec3d(depth, width / 2 + kFingerWidthM, kHalfHeight), false};
}

GripperBox PalmBox(double width) {
  return {
      Vec3d(-(kGripperDepthBaseM + kPalmThicknessM), -(width / 2 + kFingerWidthM), -kHalfHeight),
      Vec3d(-kGripperDepthBaseM, width / 2 + kFingerWidthM, kHalfHeight), false};
}

GripperBox InnerBox(double width, double depth) {
  return {Vec3d(-kGripperDepthBaseM, -width / 2, -kHalfHeight),
          Vec3d(depth, width / 2, kHalfHeight), true};
}

Bounds3d GripperBoundsInGripperFrame(double width, double depth) {
  const double half_y = std::max(std::abs(width / 2 + kFingerWidthM), std::abs(width / 2));
  return Bounds3d(Vec3d(-(kGripperDepthBaseM + kPalmThicknessM), -half_y, -kHalfHeight),
                  Vec3d(std::max(depth, -kGripperDepthBaseM), half_y, kHalfHeight));
}

GripperRegion ClassifyGripperPoint(const Vec3d& q, double width, double depth) {
  // The masks of graspnetAPI eval_utils.collision_detection, term by term.
  const bool m1 = q.z() > -kHalfHeight && q.z() < kHalfHeight;
  if (!m1) return GripperRegion::kNone;
  const bool m2 = q.x() > -kGripperDepthBaseM && q.x() < depth;
  const bool m3 = q.y() > -(width / 2 + kFingerWidthM);
  const bool m4 = q.y() < -width / 2;
  const bool m5 = q.y() < (width / 2 + kFingerWidthM);
  const bool m6 = q.y() > width / 2;
  const bool m7 = q.x() > -(kGripperDepthBaseM + kPalmThicknessM) && q.x() < -kGripperDepthBaseM;
  if (m2 && m3 && m4) return GripperRegion::kLeftFinger;
  if (m2 && m5 && m6) return GripperRegion::kRightFinger;
  if (m3 && m5 && m7) return GripperRegion::kPalm;
  if (m2 && !m4 && !m6) return GripperRegion::kInner;
  return GripperRegion::kNone;
}

GripperCheckResult CheckGripperPoints(const Grasp& grasp, absl::Span<const Vec3f> points_F,
                                      const GripperCheckOptions& options) {
  return CheckPointsImpl(grasp, points_F, options);
}

GripperCheckResult CheckGripperPoints(const Grasp& grasp, absl::Span<const Vec3d> points_F,
                                      const GripperCheckOptions& options) {
  return CheckPointsImpl(grasp, points_F, options);
}

TriangleMesh GripperMeshInGripperFrame(double width, double depth,
                                       const GripperMeshOptions& options) {
  TriangleMesh mesh;
  AppendGripper(
      width, depth, options, [](const Vec3d& c) { return c; }, &mesh);
  return mesh;
}

TriangleMesh GripperMesh(const Grasp& grasp, const GripperMeshOptions& options) {
  TriangleMesh mesh;
  AppendGripper(
      grasp.width, grasp.depth, options,
      [&grasp](const Vec3d& c) -> Vec3d { return grasp.R * c + grasp.t; }, &mesh);
  return mesh;
}

TriangleMesh GripperMeshes(const GraspGroup& grasps, size_t max_grasps,
                           const GripperMeshOptions& options) {
  TriangleMesh mesh;
  const size_t n = std::min(max_grasps, grasps.size());
  for (size_t i = 0; i < n; ++i) {
    const Grasp& g = grasps[i];
    AppendGripper(
        g.width, g.depth, options, [&g](const Vec3d& c) -> Vec3d { return g.R * c + g.t; }, &mesh);
  }
  return mesh;
}

}  // namespace ngf::grasp
