// Test fixture: a 4 cm-radius sphere resting on a table plane, rendered
// exactly with Embree into RGB-D frames (no sensor noise). Labels: 0 table,
// 1 sphere; colours 90 (table) and 200 (sphere) grey.
#ifndef NGF_TESTING_SPHERE_SCENE_H_
#define NGF_TESTING_SPHERE_SCENE_H_

#include <memory>

#include "ngf/core/rgbd_frame.h"
#include "ngf/geometry/ray_caster.h"

namespace ngf::testing {

class SphereScene {
 public:
  static constexpr float kRadius = 0.04f;
  SphereScene();
  // An exact frame at T_W_C with the D435 intrinsics downsampled by `downsample`.
  RgbdFrame Render(const SE3& T_W_C, int downsample) const;
  const geometry::RayScene& ray_scene() const { return *scene_; }
  // Signed distance to the sphere ∪ table surface (negative inside), metres.
  static float Distance(const Vec3f& p);

 private:
  std::shared_ptr<const geometry::RayScene> scene_;
};

}  // namespace ngf::testing

#endif  // NGF_TESTING_SPHERE_SCENE_H_
