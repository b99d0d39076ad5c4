#include "ngf/mapping/keyframes.h"

#include <algorithm>

namespace ngf::mapping {
namespace {

bool Overlaps(const Keyframe& cur, const Keyframe& other, Rng* rng) {
  const RgbdFrame& f = cur.frame;
  const CameraIntrinsics& K = f.intrinsics;
  const SE3 T_O_W = other.frame.T_W_C.inverse();
  const CameraIntrinsics& KO = other.frame.intrinsics;
  const double margin = 20.0 * KO.width / 1280.0;
  for (int r = 0; r < 50; ++r) {
    const int u = static_cast<int>(rng->UniformInt(K.width));
    const int v = static_cast<int>(rng->UniformInt(K.height));
    const float D = f.depth_m.at(u, v);
    if (!(D > 0)) continue;
    for (int k = 0; k < 8; ++k) {
      const double z = 0.8 * D + (0.2 * D + 0.5) * k / 7.0;
      const Vec3d p_O = T_O_W * (f.T_W_C * K.Backproject(u, v, z));
      Vec2d uv;
      if (!KO.Project(p_O, &uv)) continue;
      if (uv.x() >= margin && uv.y() >= margin && uv.x() < KO.width - margin &&
          uv.y() < KO.height - margin) {
        return true;
      }
    }
  }
  return false;
}

}  // namespace

std::vector<int> SelectWindow(const std::vector<Keyframe>& keyframes, int max_random, Rng* rng) {
  const int n = static_cast<int>(keyframes.size());
  std::vector<int> window;
  if (n == 0) return window;
  const int cur = n - 1;
  // Candidates: everything before the last two keyframes preceding the current one.
  std::vector<int> candidates;
  for (int i = 0; i < cur - 2; ++i) {
    if (Overlaps(keyframes[cur], keyframes[i], rng)) candidates.push_back(i);
  }
  for (int i = 0; i < static_cast<int>(candidates.size()) && i < max_random; ++i) {
    std::swap(candidates[i], candidates[i + rng->UniformInt(candidates.size() - i)]);
  }
  if (static_cast<int>(candidates.size()) > max_random) candidates.resize(max_random);
  std::sort(candidates.begin(), candidates.end());
  window = candidates;
  for (int i = std::max(0, cur - 2); i < cur; ++i) window.push_back(i);
  window.push_back(cur);
  return window;
}

}  // namespace ngf::mapping
