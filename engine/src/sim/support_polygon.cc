#include "support_polygon.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ngf::sim {
namespace {

double Cross(const Vec2d& o, const Vec2d& a, const Vec2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

Vec2d ClosestOnSegment(const Vec2d& a, const Vec2d& b, const Vec2d& p) {
  const Vec2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0) return a;
  const double s = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return a + s * ab;
}

}  // namespace

std::vector<Vec2d> ConvexHull2d(std::vector<Vec2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Vec2d& a, const Vec2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  std::vector<Vec2d> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

double SignedDistanceToHull(const std::vector<Vec2d>& hull, const Vec2d& p, Vec2d* nearest) {
  if (hull.empty()) {
    *nearest = p;
    return std::numeric_limits<double>::infinity();
  }
  if (hull.size() == 1) {
    *nearest = hull[0];
    return (p - hull[0]).norm();
  }
  if (hull.size() == 2) {
    *nearest = ClosestOnSegment(hull[0], hull[1], p);
    return (p - *nearest).norm();
  }
  bool inside = true;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < hull.size(); ++i) {
    const Vec2d& a = hull[i];
    const Vec2d& b = hull[(i + 1) % hull.size()];
    if (Cross(a, b, p) < 0) inside = false;
    const Vec2d q = ClosestOnSegment(a, b, p);
    const double d = (p - q).norm();
    if (d < best) {
      best = d;
      *nearest = q;
    }
  }
  return inside ? -best : best;
}

}  // namespace ngf::sim
