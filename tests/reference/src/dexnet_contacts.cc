#include "ngf/reference/dexnet_contacts.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

namespace ngf::reference {
namespace {

Vec3d F32(const Vec3d& v) {
  return Vec3d(double(float(v[0])), double(float(v[1])), double(float(v[2])));
}

// SimilarityTransform T_world_grid (scale 1/res, translation −origin/res) applied to a float32
// point.
Vec3d ObjToGrid(const SdfGrid& grid, const Vec3d& x) {
  const double inv_scale = 1.0 / grid.dx;
  const Vec3d trans = -inv_scale * grid.origin;
  return inv_scale * F32(x) + trans;
}
Vec3d GridToObj(const SdfGrid& grid, const Vec3d& x) { return grid.dx * F32(x) + grid.origin; }

bool OutOfBounds(const SdfGrid& grid, const Vec3d& c) {
  for (int a = 0; a < 3; ++a) {
    if (c[a] < 0 || c[a] >= grid.dims[a]) return true;
  }
  return false;
}

double SurfaceThresh(const SdfGrid& grid) { return grid.dx * std::sqrt(2.0) / 2; }

std::optional<Vec3d> SurfaceNormal(const SdfGrid& grid, const Vec3d& coords) {
  const double delta = 1.5;
  if (std::fabs(DexNetValueReference(grid, coords)) >= SurfaceThresh(grid)) return std::nullopt;
  std::vector<Eigen::Vector4d> X;
  for (double dx = -delta; dx <= delta; dx += delta) {
    for (double dy = -delta; dy <= delta; dy += delta) {
      for (double dz = -delta; dz <= delta; dz += delta) {
        Vec3d d(dx, dy, dz);
        if (dx != 0 || dy != 0 || dz != 0) d = delta * d / d.norm();
        const Vec3d index_coords = coords + d;
        const double v = DexNetValueReference(grid, index_coords);
        if (std::fabs(v) < SurfaceThresh(grid)) {
          X.push_back(Eigen::Vector4d(index_coords[0], index_coords[1], index_coords[2], v));
        }
      }
    }
  }
  std::stable_sort(X.begin(), X.end(),
                   [](const Eigen::Vector4d& a, const Eigen::Vector4d& b) { return a[3] < b[3]; });
  Eigen::MatrixXd A(X.size(), 3);
  for (size_t i = 0; i < X.size(); ++i) A.row(i) = X[i].head<3>().transpose();
  const Eigen::RowVector3d mean = A.colwise().mean();
  A.rowwise() -= mean;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A.transpose(), Eigen::ComputeFullU);
  Vec3d n = svd.matrixU().col(2);
  if (DexNetValueReference(grid, coords + n * 0.01) < DexNetValueReference(grid, coords)) n = -n;
  return n;
}

// Contact3D(obj, point, in_direction).normal.
std::optional<Vec3d> ContactNormal(const SdfGrid& grid, const Vec3d& point,
                                   const Vec3d& in_direction) {
  const Vec3d as_grid = ObjToGrid(grid, point);
  if (!(std::fabs(DexNetValueReference(grid, as_grid)) < SurfaceThresh(grid))) return std::nullopt;
  std::optional<Vec3d> normal = SurfaceNormal(grid, as_grid);
  if (!normal) return std::nullopt;
  if (in_direction.dot(*normal) > 0) *normal = -*normal;
  return F32(*normal);
}

bool FindContact(const SdfGrid& grid, const std::vector<Vec3d>& line_of_action, Vec3d* point,
                 Vec3d* normal) {
  bool contact_found = false;
  Vec3d pt_zc = Vec3d::Zero();  // None when !have_zc
  bool have_zc = false;
  auto keep = [&](const std::optional<Vec3d>& r) {
    have_zc = r.has_value();
    if (have_zc) pt_zc = *r;
  };
  const size_t num_pts = line_of_action.size();
  double sdf_here = 0, sdf_before = 0, sdf_before_before = 0;
  Vec3d pt_grid = Vec3d::Zero(), pt_before = Vec3d::Zero(), pt_before_before = Vec3d::Zero();
  size_t i = 0;
  while (i < num_pts && !contact_found) {
    pt_before_before = pt_before;
    pt_before = pt_grid;
    sdf_before_before = sdf_before;
    sdf_before = sdf_here;
    pt_grid = line_of_action[i];
    sdf_here = DexNetValueReference(grid, pt_grid);
    const bool on_surface = std::fabs(sdf_here) < SurfaceThresh(grid);
    if (on_surface) {
      contact_found = true;
      if (i == 0) {
        const Vec3d pt_after = line_of_action[i + 1];
        const double sdf_after = DexNetValueReference(grid, pt_after);
        const Vec3d pt_after_after = line_of_action[i + 2];
        const double sdf_after_after = DexNetValueReference(grid, pt_after_after);
        keep(DexNetZeroCrossingReference(pt_grid, sdf_here, pt_after, sdf_after, pt_after_after,
                                         sdf_after_after));
        if (!have_zc || std::fabs(sdf_after) < std::fabs(sdf_here)) contact_found = false;
      } else if (i == line_of_action.size() - 1) {
        keep(DexNetZeroCrossingReference(pt_before_before, sdf_before_before, pt_before, sdf_before,
                                         pt_grid, sdf_here));
        if (!have_zc) contact_found = false;
      } else {
        const Vec3d pt_after = line_of_action[i + 1];
        const double sdf_after = DexNetValueReference(grid, pt_after);
        keep(DexNetZeroCrossingReference(pt_before, sdf_before, pt_grid, sdf_here, pt_after,
                                         sdf_after));
        if (!have_zc || std::fabs(sdf_after) < std::fabs(sdf_here)) contact_found = false;
      }
    }
    i = i + 1;
  }
  if (!contact_found) return false;
  *point = GridToObj(grid, pt_zc);
  Vec3d in_direction_grid = line_of_action.back() - line_of_action.front();
  in_direction_grid = in_direction_grid / in_direction_grid.norm();
  const Vec3d in_direction = F32(in_direction_grid);
  const std::optional<Vec3d> n = ContactNormal(grid, *point, in_direction);
  if (!n) return false;
  *normal = *n;
  return true;
}

std::vector<Vec3d> LineOfAction(const SdfGrid& grid, const Vec3d& g, const Vec3d& axis,
                                double width, int num_samples) {
  num_samples = std::max(num_samples, 3);
  const double stop = width / 2 - 0.0 / 2;
  const double step = stop / (num_samples - 1);
  std::vector<Vec3d> line;
  for (int k = 0; k < num_samples; ++k) {
    const double t = k == num_samples - 1 ? stop : k * step;
    line.push_back(ObjToGrid(grid, g + t * axis));
  }
  return line;
}

}  // namespace

double DexNetValueReference(const SdfGrid& grid, const Vec3d& coords) {
  if (OutOfBounds(grid, coords)) {
    // Not transcribed (dex-net measures to random surface nodes): the same bound as the product.
    Vec3d c;
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(coords[a], 0.0, double(grid.dims[a] - 1));
    return grid.dx * (coords - c).norm() +
           std::fabs(
               grid.at(int(std::lround(c[0])), int(std::lround(c[1])), int(std::lround(c[2]))));
  }
  Vec3d buf;
  for (int a = 0; a < 3; ++a) buf[a] = std::max(0.0, std::min(coords[a], double(grid.dims[a] - 1)));
  const Vec3d min_coords(std::floor(buf[0]), std::floor(buf[1]), std::floor(buf[2]));
  const Vec3d max_coords = min_coords + Vec3d::Ones();
  static const int kMinX[4] = {0, 2, 3, 5}, kMaxX[4] = {1, 4, 6, 7};
  static const int kMinY[4] = {0, 1, 3, 6}, kMaxY[4] = {2, 4, 5, 7};
  static const int kMinZ[4] = {0, 1, 2, 4}, kMaxZ[4] = {3, 5, 6, 7};
  Eigen::Matrix<double, 8, 3> points;
  for (int q = 0; q < 4; ++q) {
    points(kMinX[q], 0) = min_coords[0];
    points(kMaxX[q], 0) = max_coords[0];
    points(kMinY[q], 1) = min_coords[1];
    points(kMaxY[q], 1) = max_coords[1];
    points(kMinZ[q], 2) = min_coords[2];
    points(kMaxZ[q], 2) = max_coords[2];
  }
  double sd = 0.0;
  for (int i = 0; i < 8; ++i) {
    const Vec3d p = points.row(i).transpose();
    double v = 0.0;
    if (!OutOfBounds(grid, p)) v = grid.at(int(p[0]), int(p[1]), int(p[2]));
    double w = 1.0;
    for (int a = 0; a < 3; ++a) w *= -std::fabs(p[a] - buf[a]) + 1;
    sd = sd + w * v;
  }
  return sd;
}

std::optional<Vec3d> DexNetZeroCrossingReference(const Vec3d& x1, double y1, const Vec3d& x2,
                                                 double y2, const Vec3d& x3, double y3) {
  const double eps = 1.0;
  Vec3d v = x2 - x1;
  v = v / v.norm();
  int k = 0;
  while (k < 3 && v[k] == 0) ++k;
  if (k == 3) return std::nullopt;
  const double t1 = 0;
  const double t2 = (x2 - x1)[k] / v[k];
  const double t3 = (x3 - x1)[k] / v[k];
  Eigen::Matrix3d X;
  X << t1 * t1, t1, 1, t2 * t2, t2, 1, t3 * t3, t3, 1;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(X);
  if (!lu.isInvertible()) return std::nullopt;
  const Vec3d w = lu.solve(Vec3d(y1, y2, y3));
  // np.roots: leading zeros stripped, then the companion matrix's eigenvalues,
  // larger magnitude first.
  std::vector<std::complex<double>> possible_t;
  if (w[0] != 0) {
    Eigen::Matrix2d companion;
    companion << -w[1] / w[0], -w[2] / w[0], 1, 0;
    const Eigen::EigenSolver<Eigen::Matrix2d> es(companion);
    for (int r = 0; r < 2; ++r) possible_t.push_back(es.eigenvalues()[r]);
    std::sort(possible_t.begin(), possible_t.end(),
              [](auto a, auto b) { return std::abs(a) > std::abs(b); });
  } else if (w[1] != 0) {
    possible_t.push_back(-w[2] / w[1]);
  }
  std::optional<double> t_zc;
  for (const auto& t : possible_t) {
    if (0 <= t.real() && t.real() <= 10 && t.imag() == 0) t_zc = t.real();
  }
  if (std::fabs(w[0]) < 1e-10) return std::nullopt;
  if (!t_zc) t_zc = -w[1] / (2 * w[0]);
  if (*t_zc < -eps || *t_zc > eps) return std::nullopt;
  return x1 + *t_zc * v;
}

DexNetContactsReference DexNetCloseFingersReference(const SdfGrid& grid, const Vec3d& center,
                                                    const Vec3d& axis, double width) {
  DexNetContactsReference out;
  const double grasp_width_grid = (1.0 / grid.dx) * width;
  const int num_samples = int(2 * grasp_width_grid / 2);
  const Vec3d g1 = center - (width / 2) * axis;
  const Vec3d g2 = center + (width / 2) * axis;
  const std::vector<Vec3d> line1 = LineOfAction(grid, g1, axis, width, num_samples);
  const std::vector<Vec3d> line2 = LineOfAction(grid, g2, -axis, width, num_samples);
  out.jaw_found[0] = FindContact(grid, line1, &out.point[0], &out.normal[0]);
  out.jaw_found[1] = FindContact(grid, line2, &out.point[1], &out.normal[1]);
  out.found = out.jaw_found[0] && out.jaw_found[1];
  return out;
}

double DexNetGraspScoreReference(const DexNetContactsReference& c) {
  auto force_closure = [&](double friction_coef) {
    if (!c.found) return false;
    const Vec3d p1 = c.point[0], p2 = c.point[1];
    const Vec3d n1 = -c.normal[0], n2 = -c.normal[1];
    if (p1 == p2) return false;
    const Vec3d normals[2] = {n1, n2}, contacts[2] = {p1, p2}, others[2] = {p2, p1};
    for (int s = 0; s < 2; ++s) {
      const Vec3d diff = others[s] - contacts[s];
      const double normal_proj = std::fabs(normals[s].dot(diff)) / normals[s].norm();
      const double alpha = std::acos(normal_proj / diff.norm());
      if (alpha > std::atan(friction_coef)) return false;  // NaN passes
    }
    return true;
  };
  const double fc_list[6] = {1.2, 1.0, 0.8, 0.6, 0.4, 0.2};
  bool is_force_closure = false;
  double quality = -1;
  for (int i = 0; i < 6; ++i) {
    const bool tmp = is_force_closure;
    is_force_closure = force_closure(fc_list[i]);
    if (tmp && !is_force_closure) {
      quality = fc_list[i - 1];
      break;
    } else if (is_force_closure && i == 5) {
      quality = fc_list[i];
      break;
    } else if (i == 0 && !is_force_closure) {
      break;
    }
  }
  return quality;
}

}  // namespace ngf::reference
