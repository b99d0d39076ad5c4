// Eigen aliases used across ngf. Geometry is double precision at the API
// boundary (poses, intrinsics); bulk data (mesh vertices, rays, images) is float.
#ifndef NGF_CORE_TYPES_H_
#define NGF_CORE_TYPES_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace ngf {

using Vec2d = Eigen::Vector2d;
using Vec3d = Eigen::Vector3d;
using Vec4d = Eigen::Vector4d;
using Vec2f = Eigen::Vector2f;
using Vec3f = Eigen::Vector3f;
using Vec3i = Eigen::Vector3i;
using Mat3d = Eigen::Matrix3d;
using Mat4d = Eigen::Matrix4d;
using Mat3f = Eigen::Matrix3f;
using Quatd = Eigen::Quaterniond;

// An 8-bit RGB colour.
struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

}  // namespace ngf

#endif  // NGF_CORE_TYPES_H_
