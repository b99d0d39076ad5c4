#include "testing/sphere_scene.h"

#include <algorithm>

#include "ngf/geometry/mesh_ops.h"

namespace ngf::testing {

SphereScene::SphereScene() {
  auto sphere = std::make_shared<const TriangleMesh>(
      geometry::MakeSphere(Vec3f(0.0f, 0.0f, kRadius), kRadius, 64, 128));
  auto table = std::make_shared<const TriangleMesh>(
      geometry::MakeBox(Vec3f(-0.5f, -0.5f, -0.05f), Vec3f(0.5f, 0.5f, 0.0f)));
  auto s1 = *geometry::MeshShape::Create(sphere);
  auto s2 = *geometry::MeshShape::Create(table);
  scene_ = *geometry::RayScene::Build({{s2, SE3::Identity(), 0}, {s1, SE3::Identity(), 1}});
}

RgbdFrame SphereScene::Render(const SE3& T_W_C, int downsample) const {
  RgbdFrame f;
  f.intrinsics = *CameraIntrinsics::RealSenseD435().Downsampled(downsample);
  f.T_W_C = T_W_C;
  geometry::RayHits hits;
  scene_->CastCamera(f.intrinsics, T_W_C, &hits);
  f.depth_m = DepthImage(f.intrinsics.width, f.intrinsics.height, 1, 0.0f);
  f.rgb = ColorImage(f.intrinsics.width, f.intrinsics.height, 3, 0);
  f.label = LabelImage(f.intrinsics.width, f.intrinsics.height, 1, 0);
  for (size_t i = 0; i < hits.size(); ++i) {
    if (!hits.hit(i)) continue;
    f.depth_m.data()[i] = hits.t[i];
    f.label.data()[i] = static_cast<uint8_t>(hits.geometry_id[i]);
    const uint8_t c = hits.geometry_id[i] == 1 ? 200 : 90;
    for (int k = 0; k < 3; ++k) f.rgb.data()[3 * i + k] = c;
  }
  return f;
}

float SphereScene::Distance(const Vec3f& p) {
  const float sphere = (p - Vec3f(0, 0, kRadius)).norm() - kRadius;
  return std::min(sphere, p.z());
}

}  // namespace ngf::testing
