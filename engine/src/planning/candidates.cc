#include "ngf/planning/candidates.h"

#include <cmath>
#include <set>

#include "ngf/core/status.h"

namespace ngf::planning {
namespace {

// Finite and rigid, as SE3::FromMatrix checks any pose given to ngf.
absl::Status CheckPose(const SE3& T, const char* what) {
  const absl::Status st = SE3::FromMatrix(T.matrix()).status();
  return st.ok() ? st : InvalidArgument(what, ": ", st.message());
}

bool Positive(double v) { return std::isfinite(v) && v > 0; }

}  // namespace

absl::StatusOr<std::vector<CandidateView>> RingCandidates(absl::Span<const SE3> poses,
                                                          const SE3& current,
                                                          absl::Span<const int> visited,
                                                          const RingOptions& options) {
  if (!Positive(options.step_m))
    return InvalidArgument("ring step_m = ", options.step_m, " must be > 0");
  if (!Positive(options.tolerance_m)) {
    return InvalidArgument("ring tolerance_m = ", options.tolerance_m, " must be > 0");
  }
  NGF_RETURN_IF_ERROR(CheckPose(current, "the current pose"));
  std::set<int> seen;
  for (int v : visited) {
    if (v < 0 || v >= static_cast<int>(poses.size())) {
      return InvalidArgument("visited view ", v, " is outside the ", poses.size(), " poses");
    }
    seen.insert(v);
  }
  std::vector<CandidateView> out;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (seen.count(static_cast<int>(i)) > 0) continue;
    const double d = (poses[i].t() - current.t()).norm();
    if (!(std::fabs(d - options.step_m) < options.tolerance_m)) continue;
    if (d < 1e-9) continue;  // the current pose itself
    out.push_back({poses[i], static_cast<int>(i)});
  }
  return out;
}

absl::StatusOr<std::vector<CandidateView>> CapCandidates(const SE3& current,
                                                         const CapOptions& options) {
  NGF_RETURN_IF_ERROR(CheckPose(current, "the current pose"));
  if (!options.center_W.allFinite()) return InvalidArgument("cap center_W is not finite");
  if (options.count < 0 || options.count > 4096) {
    return InvalidArgument("cap count = ", options.count, " is outside [0, 4096]");
  }
  const Vec3d axis = current.t() - options.center_W;
  const double radius = axis.norm();
  if (!(radius > 1e-6)) return InvalidArgument("cap: the current camera is at the centre");
  if (!Positive(options.step_m) || options.step_m > 2 * radius) {
    return InvalidArgument("cap step_m = ", options.step_m, " must be in (0, ", 2 * radius,
                           "] (the sphere's diameter)");
  }
  if (!std::isfinite(options.min_elevation_rad)) {
    return InvalidArgument("cap min_elevation_rad = ", options.min_elevation_rad, " is not finite");
  }
  // The circle of points on the sphere a chord step_m from the current centre: angle θ from the
  // current direction with step = 2·R·sin(θ/2).
  const Vec3d u = axis / radius;
  const double theta = 2 * std::asin(std::min(1.0, options.step_m / (2 * radius)));
  // A reference direction perpendicular to u: towards the zenith when possible.
  Vec3d e1 = Vec3d::UnitZ() - Vec3d::UnitZ().dot(u) * u;
  if (e1.norm() < 1e-6) e1 = Vec3d::UnitX() - Vec3d::UnitX().dot(u) * u;
  e1.normalize();
  const Vec3d e2 = u.cross(e1);
  std::vector<CandidateView> out;
  for (int k = 0; k < options.count; ++k) {
    const double phi = 2 * M_PI * k / options.count;
    const Vec3d dir =
        std::cos(theta) * u + std::sin(theta) * (std::cos(phi) * e1 + std::sin(phi) * e2);
    const Vec3d eye = options.center_W + radius * dir;
    if (std::asin(std::clamp(dir.z(), -1.0, 1.0)) < options.min_elevation_rad) continue;
    if (options.reachable_centers && !options.reachable_centers->Contains(eye)) continue;
    // Looking straight down has no horizontal image x: use the current camera's x axis.
    const Vec3d up = std::fabs(dir.z()) > 1 - 1e-9 ? Vec3d(-current.R().col(1)) : Vec3d::UnitZ();
    out.push_back({LookAt(eye, options.center_W, up), -1});
  }
  return out;
}

absl::Status ValidateCandidates(absl::Span<const CandidateView> candidates) {
  for (size_t i = 0; i < candidates.size(); ++i) {
    const absl::Status st = CheckPose(candidates[i].T_W_C, "the pose");
    if (!st.ok()) return InvalidArgument("candidate ", i, ": ", st.message());
  }
  return absl::OkStatus();
}

}  // namespace ngf::planning
