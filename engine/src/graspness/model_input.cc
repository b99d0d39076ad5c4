#include "ngf/graspness/model_input.h"

#include "graspness/depth_geometry.h"
#include "ngf/core/status.h"

namespace ngf::graspness {

absl::StatusOr<std::vector<float>> PrepareGraspnessInput(const RgbdFrame& frame) {
  NGF_RETURN_IF_ERROR(frame.Validate());
  NGF_ASSIGN_OR_RETURN(const internal::DepthCloud c, internal::BackprojectDepth(frame));
  std::vector<int> radius_px;
  const std::vector<Vec3f> normals =
      internal::DepthNormals(c, internal::NormalOptions{}, frame.intrinsics, &radius_px);
  const size_t plane = static_cast<size_t>(c.width) * c.height;
  std::vector<float> out(kGraspnessInputChannels * plane, 0.0f);
  const Eigen::Matrix3f R = frame.T_W_C.R().cast<float>();
  const Vec3f t = frame.T_W_C.t().cast<float>();
  for (size_t i = 0; i < plane; ++i) {
    if (!c.valid[i]) continue;
    out[i] = c.points_C[i].z();
    out[plane + i] = (R * c.points_C[i] + t).z();
    for (int k = 0; k < 3; ++k) out[(2 + k) * plane + i] = normals[i][k];
  }
  return out;
}

}  // namespace ngf::graspness
