#include "ngf/grasp/approach_views.h"

#include <cmath>

namespace ngf::grasp {

std::vector<Vec3d> GenerateApproachViews(int n) {
  std::vector<Vec3d> views;
  if (n <= 0) return views;
  views.reserve(n);
  const double phi = (std::sqrt(5.0) - 1.0) / 2.0;
  const double kPi = 3.14159265358979323846;
  for (int i = 0; i < n; ++i) {
    const double z = (2.0 * i + 1.0) / n - 1.0;
    const double r = std::sqrt(1.0 - z * z);
    const double a = 2.0 * i * kPi * phi;
    views.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  return views;
}

const std::vector<Vec3d>& TemplateViews() {
  static const std::vector<Vec3d>* const kViews =
      new std::vector<Vec3d>(GenerateApproachViews(kNumApproachViews));
  return *kViews;
}

Mat3d ViewpointToMatrix(const Vec3d& towards, double angle_rad) {
  const Vec3d x = towards / towards.norm();
  // [−x_y, x_x, 0] has the direction of graspnetAPI's un-normalised axis_y;
  // hypot avoids underflow for directions very close to ±z.
  const double len = std::hypot(x.x(), x.y());
  const Vec3d y = len == 0.0 ? Vec3d(0, 1, 0) : Vec3d(-x.y() / len, x.x() / len, 0.0);
  const Vec3d z = x.cross(y);
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Mat3d R;
  // [x y z] · [[1,0,0],[0,c,−s],[0,s,c]].
  R.col(0) = x;
  R.col(1) = c * y + s * z;
  R.col(2) = -s * y + c * z;
  return R;
}

int NearestView(absl::Span<const Vec3d> views, const Vec3d& direction) {
  if (views.empty()) return -1;
  int best = 0;
  double best_dot = views[0].dot(direction);
  for (size_t i = 1; i < views.size(); ++i) {
    const double d = views[i].dot(direction);
    if (d > best_dot) {
      best_dot = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

int NearestTemplateView(const Vec3d& direction) { return NearestView(TemplateViews(), direction); }

}  // namespace ngf::grasp
