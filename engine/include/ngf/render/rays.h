// Camera rays and ray–box clipping for volume rendering.
//
// A camera ray of pixel (u, v) at any resolution starts at the camera centre
// and points along R_W_C·((u − cx)/fx, (v − cy)/fy, 1): its direction has unit
// z in the camera frame, so the ray parameter t equals z-depth (the sensor's
// depth). Integer (u, v) are pixel centres of the given intrinsics; pass
// CameraIntrinsics::Downsampled(f) for coarser images (pixel centres preserved).
#ifndef NGF_RENDER_RAYS_H_
#define NGF_RENDER_RAYS_H_

#include <cstdint>
#include <vector>

#include "ngf/core/bounds.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"

namespace ngf::render {

struct Ray {
  Vec3f origin = Vec3f::Zero();
  Vec3f direction = Vec3f::UnitZ();  // unit camera-z component; not normalised
  float depth_m = 0.0f;              // measured z-depth, 0 = none
  uint32_t pixel = 0;                // v·width + u of its image
};

// The ray of pixel (u, v).
Ray PixelRay(const CameraIntrinsics& K, const SE3& T_W_C, float u, float v);
// Every pixel's ray, row-major.
std::vector<Ray> CameraRays(const CameraIntrinsics& K, const SE3& T_W_C);

// Slab test: the parameter interval [t_enter, t_exit] of o + t·d inside `box`
// (t_enter clamped to ≥ 0). False when the ray misses the box.
bool IntersectBox(const Vec3f& origin, const Vec3f& direction, const Bounds3f& box, float* t_enter,
                  float* t_exit);

}  // namespace ngf::render

#endif  // NGF_RENDER_RAYS_H_
