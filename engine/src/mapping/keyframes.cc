#include "ngf/mapping/keyframes.h"

#include <algorithm>
#include <cmath>

namespace ngf::mapping {
namespace {

bool Overlaps(const Keyframe& cur, const Keyframe& other, Rng* rng) {
  const CameraIntrinsics& K = cur.intrinsics;
  const SE3 T_O_W = other.T_W_C.inverse();
  const CameraIntrinsics& KO = other.intrinsics;
  const double margin = 20.0 * KO.width / 1280.0;
  for (int r = 0; r < 50; ++r) {
    const int u = static_cast<int>(rng->UniformInt(K.width));
    const int v = static_cast<int>(rng->UniformInt(K.height));
    const float D = cur.depth_m(u, v);
    if (!(D > 0)) continue;
    for (int k = 0; k < 8; ++k) {
      const double z = 0.8 * D + (0.2 * D + 0.5) * k / 7.0;
      const Vec3d p_O = T_O_W * (cur.T_W_C * K.Backproject(u, v, z));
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

ObservationCounter::ObservationCounter(const std::vector<Keyframe>& keyframes, float behind_m)
    : keyframes_(keyframes), behind_m_(behind_m) {
  T_C_W_.reserve(keyframes.size());
  for (const Keyframe& k : keyframes) T_C_W_.push_back(k.T_W_C.inverse());
}

int ObservationCounter::Count(const Vec3d& p_W) const {
  int n = 0;
  for (size_t i = 0; i < keyframes_.size(); ++i) {
    const Keyframe& k = keyframes_[i];
    const Vec3d p_C = T_C_W_[i] * p_W;
    Vec2d uv;
    if (!k.intrinsics.Project(p_C, &uv) || !k.intrinsics.InImage(uv.x(), uv.y())) continue;
    const int u = std::clamp(static_cast<int>(std::lround(uv.x())), 0, k.intrinsics.width - 1);
    const int v = std::clamp(static_cast<int>(std::lround(uv.y())), 0, k.intrinsics.height - 1);
    const float D = k.depth_m(u, v);
    if (D > 0 && p_C.z() <= D + behind_m_) ++n;
  }
  return n;
}

Keyframe Keyframe::FromFrame(const RgbdFrame& frame, const FloatImage& graspness) {
  Keyframe kf;
  kf.intrinsics = frame.intrinsics;
  kf.T_W_C = frame.T_W_C;
  const int W = frame.depth_m.width(), H = frame.depth_m.height();
  kf.depth_q = Image<uint16_t>(W, H, 1, 0);
  for (size_t i = 0; i < kf.depth_q.num_pixels(); ++i) {
    const float q = std::round(frame.depth_m.data()[i] / kKeyframeDepthUnit_m);
    kf.depth_q.data()[i] = (q > 0 && q <= 65535.0f) ? static_cast<uint16_t>(q) : 0;
  }
  kf.rgb = frame.rgb;
  if (!graspness.empty()) {
    kf.graspness_q = Image<uint16_t>(W, H, 1, 0);
    for (size_t i = 0; i < kf.graspness_q.num_pixels(); ++i) {
      const float g = std::clamp(graspness.data()[i], 0.0f, 1.0f);
      kf.graspness_q.data()[i] = static_cast<uint16_t>(std::lround(g * 65535.0f));
    }
  }
  return kf;
}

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
