#include "ngf/sim/perception_space.h"

#include <algorithm>
#include <cmath>

#include "ngf/core/random.h"
#include "ngf/core/status.h"

namespace ngf::sim {

absl::StatusOr<PerceptionSpace> PerceptionSpace::Create(const PerceptionSpaceConfig& c) {
  if (c.num_views < c.num_rings || c.num_rings < 1) {
    return InvalidArgument("perception space needs num_views >= num_rings >= 1, got num_views=",
                           c.num_views, " num_rings=", c.num_rings);
  }
  if (!(c.radius_m > 0))
    return InvalidArgument("perception space radius_m must be > 0, got ", c.radius_m);
  const double top = c.min_elevation_rad + (c.num_rings - 1) * c.ring_step_rad;
  if (c.min_elevation_rad < 0 || top >= M_PI / 2) {
    return InvalidArgument("perception space elevations must lie in [0, 90) deg; top ring at ",
                           top * 180 / M_PI, " deg");
  }
  // Points per ring ∝ cos(elevation), largest-remainder rounding to num_views.
  std::vector<double> weight(c.num_rings);
  double total = 0;
  for (int k = 0; k < c.num_rings; ++k) {
    weight[k] = std::cos(c.min_elevation_rad + k * c.ring_step_rad);
    total += weight[k];
  }
  std::vector<int> count(c.num_rings);
  std::vector<std::pair<double, int>> remainder;
  int assigned = 0;
  for (int k = 0; k < c.num_rings; ++k) {
    const double exact = c.num_views * weight[k] / total;
    count[k] = std::max(1, static_cast<int>(std::floor(exact)));
    assigned += count[k];
    remainder.emplace_back(exact - std::floor(exact), k);
  }
  std::sort(remainder.begin(), remainder.end(), std::greater<>());
  for (size_t r = 0; assigned < c.num_views; r = (r + 1) % remainder.size()) {
    ++count[remainder[r].second];
    ++assigned;
  }
  for (int k = c.num_rings - 1; assigned > c.num_views; k = (k + c.num_rings - 1) % c.num_rings) {
    if (count[k] > 1) {
      --count[k];
      --assigned;
    }
  }

  PerceptionSpace space;
  space.config_ = c;
  const double span = c.azimuth_max_rad - c.azimuth_min_rad;
  for (int k = 0; k < c.num_rings; ++k) {
    const double el = c.min_elevation_rad + k * c.ring_step_rad;
    for (int j = 0; j < count[k]; ++j) {
      const int jj = (k % 2 == 0) ? j : count[k] - 1 - j;  // boustrophedon
      const double az = c.azimuth_min_rad + span * (jj + 0.5) / count[k];
      const Vec3d eye = c.target_W + c.radius_m * Vec3d(std::cos(el) * std::cos(az),
                                                        std::cos(el) * std::sin(az), std::sin(el));
      space.poses_.push_back(LookAt(eye, c.target_W, Vec3d::UnitZ()));
      space.ring_.push_back(k);
    }
  }
  return space;
}

absl::StatusOr<SE3> PerceptionSpace::Pose(int i) const {
  if (i < 0 || i >= size()) {
    return OutOfRange("view index ", i, " out of range [0, ", size() - 1, "]");
  }
  return poses_[i];
}

std::vector<int> PerceptionSpace::Neighbors(int i, double min_m, double max_m) const {
  std::vector<std::pair<double, int>> found;
  const Vec3d& c = poses_[i].t();
  for (int j = 0; j < size(); ++j) {
    if (j == i) continue;
    const double d = (poses_[j].t() - c).norm();
    if (d >= min_m && d <= max_m) found.emplace_back(d, j);
  }
  std::sort(found.begin(), found.end());
  std::vector<int> out;
  for (const auto& [d, j] : found) out.push_back(j);
  return out;
}

absl::StatusOr<std::vector<int>> PerceptionSpace::RandomWalk(int start, int steps,
                                                             uint64_t seed) const {
  NGF_RETURN_IF_ERROR(Pose(start).status());
  constexpr int kMaxSteps = 100000;  // a walk longer than this is a caller's error, not work
  if (steps < 0 || steps > kMaxSteps) {
    return OutOfRange("random walk steps must be in [0, ", kMaxSteps, "], got ", steps);
  }
  Rng rng(seed);
  std::vector<int> walk = {start};
  std::vector<bool> visited(size(), false);
  visited[start] = true;
  for (int s = 0; s < steps; ++s) {
    const std::vector<int> ring = Neighbors(walk.back());
    if (ring.empty()) break;
    std::vector<int> fresh;
    for (int j : ring) {
      if (!visited[j]) fresh.push_back(j);
    }
    const std::vector<int>& pool = fresh.empty() ? ring : fresh;
    const int next = pool[rng.UniformInt(pool.size())];
    visited[next] = true;
    walk.push_back(next);
  }
  return walk;
}

}  // namespace ngf::sim
