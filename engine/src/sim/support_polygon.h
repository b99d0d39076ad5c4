// 2D convex hulls of support points, used to judge static stability
// (private to sim).
#ifndef NGF_SIM_SUPPORT_POLYGON_H_
#define NGF_SIM_SUPPORT_POLYGON_H_

#include <vector>

#include "ngf/core/types.h"

namespace ngf::sim {

// Convex hull, counter-clockwise, no collinear points (Andrew's monotone chain).
// Returns 1 point for coincident input and 2 for collinear input.
std::vector<Vec2d> ConvexHull2d(std::vector<Vec2d> points);

// Signed distance from `p` to the hull: negative inside (depth to the nearest
// edge), positive outside. For a 1- or 2-point hull the distance to the
// point/segment (never negative). `nearest` receives the closest hull point.
double SignedDistanceToHull(const std::vector<Vec2d>& hull, const Vec2d& p, Vec2d* nearest);

}  // namespace ngf::sim

#endif  // NGF_SIM_SUPPORT_POLYGON_H_
