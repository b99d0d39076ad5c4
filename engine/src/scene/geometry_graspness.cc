#include "ngf/scene/geometry_graspness.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "ngf/core/rgbd_frame.h"
#include "ngf/core/status.h"
#include "ngf/geometry/ray_caster.h"

namespace ngf::scene {

absl::StatusOr<std::shared_ptr<const TriangleMesh>> GeometryPredictedGraspnessMesh(
    std::shared_ptr<const TriangleMesh> mesh_W, const graspness::GraspnessModel& model,
    const CameraIntrinsics& intrinsics, absl::Span<const SE3> views_T_W_C) {
  if (mesh_W == nullptr || mesh_W->num_faces() == 0) {
    return InvalidArgument("GeometryPredictedGraspnessMesh: the mesh is empty");
  }
  if (views_T_W_C.empty()) return InvalidArgument("GeometryPredictedGraspnessMesh: no views");
  NGF_RETURN_IF_ERROR(intrinsics.Validate());
  NGF_ASSIGN_OR_RETURN(const auto rays, geometry::RayScene::FromMesh(mesh_W));
  std::vector<double> sum(mesh_W->num_vertices(), 0.0);
  std::vector<int> count(mesh_W->num_vertices(), 0);
  geometry::RayHits hits;
  for (const SE3& T_W_C : views_T_W_C) {
    rays->CastCamera(intrinsics, T_W_C, &hits);
    RgbdFrame frame;
    frame.intrinsics = intrinsics;
    frame.T_W_C = T_W_C;
    frame.depth_m = DepthImage(intrinsics.width, intrinsics.height, 1, 0.0f);
    for (size_t i = 0; i < hits.size(); ++i) {
      if (hits.hit(i)) frame.depth_m.data()[i] = hits.t[i];
    }
    NGF_ASSIGN_OR_RETURN(const FloatImage g, model.Predict(frame));
    for (size_t i = 0; i < hits.size(); ++i) {
      if (!hits.hit(i)) continue;
      for (uint32_t v : mesh_W->faces[hits.primitive_id[i]]) {
        sum[v] += g.data()[i];
        ++count[v];
      }
    }
  }
  auto out = std::make_shared<TriangleMesh>(*mesh_W);
  std::vector<float> graspness(out->num_vertices(), 0.0f);
  for (size_t v = 0; v < graspness.size(); ++v) {
    if (count[v] > 0) graspness[v] = static_cast<float>(sum[v] / count[v]);
  }
  auto it = std::find_if(out->vertex_scalars.begin(), out->vertex_scalars.end(),
                         [](const auto& s) { return s.first == "graspness"; });
  if (it != out->vertex_scalars.end()) {
    it->second = std::move(graspness);
  } else {
    out->vertex_scalars.emplace_back("graspness", std::move(graspness));
  }
  return std::shared_ptr<const TriangleMesh>(std::move(out));
}

}  // namespace ngf::scene
