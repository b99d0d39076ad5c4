#include "ngf/render/rays.h"

#include <algorithm>
#include <limits>

namespace ngf::render {

Ray PixelRay(const CameraIntrinsics& K, const SE3& T_W_C, float u, float v) {
  Ray r;
  r.origin = T_W_C.t().cast<float>();
  r.direction = (T_W_C.R() * K.RayDirection(u, v)).cast<float>();
  r.pixel = static_cast<uint32_t>(static_cast<int>(v) * K.width + static_cast<int>(u));
  return r;
}

std::vector<Ray> CameraRays(const CameraIntrinsics& K, const SE3& T_W_C) {
  std::vector<Ray> rays;
  rays.reserve(static_cast<size_t>(K.width) * K.height);
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) rays.push_back(PixelRay(K, T_W_C, u, v));
  }
  return rays;
}

bool IntersectBox(const Vec3f& o, const Vec3f& d, const Bounds3f& box, float* t_enter,
                  float* t_exit) {
  float t0 = 0.0f, t1 = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0f) {
      if (o[k] < box.min[k] || o[k] > box.max[k]) return false;
      continue;
    }
    const float inv = 1.0f / d[k];
    float a = (box.min[k] - o[k]) * inv, b = (box.max[k] - o[k]) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  *t_enter = t0;
  *t_exit = t1;
  return true;
}

}  // namespace ngf::render
