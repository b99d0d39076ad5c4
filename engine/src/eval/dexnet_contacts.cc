#include "ngf/eval/dexnet_contacts.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ngf/core/status.h"

namespace ngf::eval {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNormalDelta = 1.5;  // surface_normal's sphere radius, cells

// autolab_core casts every point and direction to float32 before transforming it.
Vec3d Float32(const Vec3d& v) { return v.cast<float>().cast<double>(); }

// Sdf3D's corner order (offsets from floor(g)) of the trilinear lookup.
constexpr int kCorners[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1},
                                {1, 1, 0}, {0, 1, 1}, {1, 0, 1}, {1, 1, 1}};

// numpy.linspace(0, stop, n) (n ≥ 2): i·step with the last sample exactly `stop`.
double Linspace(double stop, int n, int i) {
  if (i == n - 1) return stop;
  return static_cast<double>(i) * (stop / static_cast<double>(n - 1));
}

}  // namespace

double DexNetRequiredFriction(const SdfJawContacts& c) {
  if (!c.found) return kInf;
  if (c.point[0] == c.point[1]) return kInf;
  double max_alpha = 0;
  for (int s = 0; s < 2; ++s) {
    const Vec3d n = -c.normal[s];
    const Vec3d diff = c.point[1 - s] - c.point[s];
    const double proj = std::fabs(n.dot(diff)) / n.norm();
    double alpha = std::acos(proj / diff.norm());
    if (std::isnan(alpha)) alpha = 0;  // dex-net: NaN > arctan(µ) is false
    max_alpha = std::max(max_alpha, alpha);
  }
  if (max_alpha >= M_PI / 2) return kInf;
  return std::tan(max_alpha);
}

std::optional<Vec3d> FindZeroCrossingQuadratic(const Vec3d& x1, double y1, const Vec3d& x2,
                                               double y2, const Vec3d& x3, double y3, double eps) {
  const Vec3d d = x2 - x1;
  const double len = d.norm();
  if (!(len > 0)) return std::nullopt;
  const Vec3d v = d / len;
  int k = 0;
  while (k < 3 && v[k] == 0) ++k;
  if (k == 3) return std::nullopt;
  const double t2 = (x2 - x1)[k] / v[k];
  const double t3 = (x3 - x1)[k] / v[k];
  Eigen::Matrix3d X;
  X << 0, 0, 1, t2 * t2, t2, 1, t3 * t3, t3, 1;
  // numpy's LinAlgError: a singular system (coincident samples).
  if (t2 == 0 || t3 == 0 || t2 == t3) return std::nullopt;
  const Vec3d w = X.partialPivLu().solve(Vec3d(y1, y2, y3));  // LAPACK gesv's pivoting
  if (std::fabs(w[0]) < 1e-10) return std::nullopt;
  // np.roots lists the larger-magnitude root first and the loop keeps the last
  // real root in [0, 10]: the smallest such root.
  std::optional<double> t_zc;
  const double disc = w[1] * w[1] - 4 * w[0] * w[2];
  if (disc >= 0) {
    const double q = -0.5 * (w[1] + std::copysign(std::sqrt(disc), w[1]));
    double r[2] = {q / w[0], q != 0 ? w[2] / q : q / w[0]};
    if (std::fabs(r[0]) < std::fabs(r[1])) std::swap(r[0], r[1]);
    for (double t : r) {
      if (t >= 0 && t <= 10) t_zc = t;
    }
  }
  const double t = t_zc.has_value() ? *t_zc : -w[1] / (2 * w[0]);  // else the vertex
  if (t < -eps || t > eps) return std::nullopt;
  return x1 + t * v;
}

absl::StatusOr<std::shared_ptr<const DexNetSdf>> DexNetSdf::Create(SdfGrid grid) {
  NGF_RETURN_IF_ERROR(grid.Validate());
  return std::shared_ptr<const DexNetSdf>(new DexNetSdf(std::move(grid)));
}

DexNetSdf::DexNetSdf(SdfGrid grid) : grid_(std::move(grid)) {
  surface_threshold_ = grid_.dx * std::sqrt(2.0) / 2;
  inv_dx_ = 1.0 / grid_.dx;
  grid_translation_ = -inv_dx_ * grid_.origin;
}

Vec3d DexNetSdf::ToGrid(const Vec3d& p_O) const {
  return inv_dx_ * Float32(p_O) + grid_translation_;
}

Vec3d DexNetSdf::ToObject(const Vec3d& g) const { return grid_.dx * Float32(g) + grid_.origin; }

double DexNetSdf::Value(const Vec3d& g) const {
  const Vec3i& dims = grid_.dims;
  Vec3d c;
  bool out = false;
  for (int a = 0; a < 3; ++a) {
    if (!(g[a] >= 0 && g[a] < dims[a])) out = true;  // NaN counts as out
    c[a] = std::max(0.0, std::min(g[a], static_cast<double>(dims[a] - 1)));
  }
  if (out) {
    const Vec3d gap = g - c;
    const double gap_m = gap.allFinite() ? grid_.dx * gap.norm() : kInf;
    return gap_m + std::fabs(grid_.at(static_cast<int>(std::lround(c.x())),
                                      static_cast<int>(std::lround(c.y())),
                                      static_cast<int>(std::lround(c.z()))));
  }
  const Vec3d lo(std::floor(c.x()), std::floor(c.y()), std::floor(c.z()));
  double sd = 0.0;
  for (const auto& corner : kCorners) {
    const Vec3d p = lo + Vec3d(corner[0], corner[1], corner[2]);
    double v = 0.0;
    if (p.x() < dims.x() && p.y() < dims.y() && p.z() < dims.z()) {
      v = grid_.at(static_cast<int>(p.x()), static_cast<int>(p.y()), static_cast<int>(p.z()));
    }
    const double w = ((1.0 - std::fabs(p.x() - c.x())) * (1.0 - std::fabs(p.y() - c.y()))) *
                     (1.0 - std::fabs(p.z() - c.z()));
    sd = sd + w * v;
  }
  return sd;
}

bool DexNetSdf::OnSurface(const Vec3d& g, double* value) const {
  const double v = Value(g);
  if (value != nullptr) *value = v;
  return std::fabs(v) < surface_threshold_;
}

std::optional<Vec3d> DexNetSdf::SurfaceNormal(const Vec3d& g) const {
  const double here = Value(g);
  if (!(std::fabs(here) < surface_threshold_)) return std::nullopt;
  // The band points among g and 26 points on a 1.5-cell sphere around it.
  Vec3d sum = Vec3d::Zero();
  Vec3d points[27];  // no allocation: this runs twice per tested grasp
  int count = 0;
  for (int a = -1; a <= 1; ++a) {
    for (int b = -1; b <= 1; ++b) {
      for (int c = -1; c <= 1; ++c) {
        Vec3d d(a * kNormalDelta, b * kNormalDelta, c * kNormalDelta);
        if (a != 0 || b != 0 || c != 0) d = (kNormalDelta * d) / d.norm();
        const Vec3d q = g + d;
        if (std::fabs(Value(q)) < surface_threshold_) {
          points[count++] = q;
          sum += q;
        }
      }
    }
  }
  const Vec3d mean = sum / static_cast<double>(count);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int k = 0; k < count; ++k) scatter += (points[k] - mean) * (points[k] - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  Vec3d n = eig.eigenvectors().col(0);  // smallest eigenvalue first
  if (Value(g + n * 0.01) < here) n = -n;
  return n;
}

bool DexNetSdf::FindContact(const std::vector<Vec3d>& line, Vec3d* point_O, Vec3d* normal_O) const {
  const int n = static_cast<int>(line.size());
  std::vector<double> s(n);
  Vec3d zc = Vec3d::Zero();
  bool found = false;
  auto refine = [&zc](const std::optional<Vec3d>& fit) {
    if (fit) zc = *fit;
    return fit.has_value();
  };
  for (int i = 0; i < n && !found; ++i) {
    if (!OnSurface(line[i], &s[i])) continue;
    found = true;
    if (i == 0) {
      const double after = Value(line[1]), after_after = Value(line[2]);
      const bool ok =
          refine(FindZeroCrossingQuadratic(line[0], s[0], line[1], after, line[2], after_after));
      if (!ok || std::fabs(after) < std::fabs(s[0])) found = false;
    } else if (i == n - 1) {
      found = refine(
          FindZeroCrossingQuadratic(line[i - 2], s[i - 2], line[i - 1], s[i - 1], line[i], s[i]));
    } else {
      const double after = Value(line[i + 1]);
      const bool ok = refine(
          FindZeroCrossingQuadratic(line[i - 1], s[i - 1], line[i], s[i], line[i + 1], after));
      if (!ok || std::fabs(after) < std::fabs(s[i])) found = false;
    }
  }
  if (!found) return false;
  // Contact3D: the refined point in the object frame, its normal from the grid.
  *point_O = ToObject(zc);
  const Vec3d in_direction = Float32((line[n - 1] - line[0]).normalized());
  const Vec3d g = ToGrid(*point_O);
  if (!OnSurface(g)) return false;
  std::optional<Vec3d> normal = SurfaceNormal(g);
  if (!normal) return false;
  if (in_direction.dot(*normal) > 0) *normal = -*normal;
  *normal_O = Float32(*normal);
  return true;
}

SdfJawContacts DexNetSdf::CloseFingers(const Vec3d& center_O, const Vec3d& axis_O,
                                       double width) const {
  SdfJawContacts out;
  const double width_grid = inv_dx_ * width;
  const double samples = 2.0 * width_grid / 2.0;
  const int n =
      std::max(std::isfinite(samples) && samples < 1e6 ? static_cast<int>(samples) : 3, 3);
  const Vec3d tip[2] = {center_O - (width / 2) * axis_O, center_O + (width / 2) * axis_O};
  const Vec3d dir[2] = {axis_O, -axis_O};
  std::vector<Vec3d> line(n);
  for (int jaw = 0; jaw < 2; ++jaw) {
    for (int i = 0; i < n; ++i) line[i] = ToGrid(tip[jaw] + Linspace(width / 2, n, i) * dir[jaw]);
    out.jaw_found[jaw] = FindContact(line, &out.point[jaw], &out.normal[jaw]);
  }
  out.found = out.jaw_found[0] && out.jaw_found[1];
  return out;
}

void DexNetSdf::CloseFingers(absl::Span<const Vec3d> centers_O, absl::Span<const Vec3d> axes_O,
                             absl::Span<const double> widths,
                             std::vector<SdfJawContacts>* out) const {
  const size_t n = std::min({centers_O.size(), axes_O.size(), widths.size()});
  out->assign(n, SdfJawContacts());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      (*out)[i] = CloseFingers(centers_O[i], axes_O[i], widths[i]);
    }
  });
}

}  // namespace ngf::eval
