// Geometry of one depth image shared by the graspness models and their input preparation (so
// training data and inference compute it the same way): the points in the camera frame, and
// unit normals from neighbours one metric support radius away.
#ifndef NGF_GRASPNESS_DEPTH_GEOMETRY_H_
#define NGF_GRASPNESS_DEPTH_GEOMETRY_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/rgbd_frame.h"

namespace ngf::graspness::internal {

// Points of a frame in the camera frame; valid[i] where the depth is > 0.
struct DepthCloud {
  int width = 0, height = 0;
  std::vector<Vec3f> points_C;
  std::vector<uint8_t> valid;
  int Index(int u, int v) const { return v * width + u; }
};

// InvalidArgument naming the pixel for a negative or non-finite depth.
absl::StatusOr<DepthCloud> BackprojectDepth(const RgbdFrame& frame);

struct NormalOptions {
  double support_radius_m = 0.008;  // neighbours this far (at the pixel's depth), 1–8 px
  double max_step_m = 0.01;         // a larger depth jump to a neighbour is a discontinuity
};

// The support radius in pixels of a point at depth z.
int SupportPx(const NormalOptions& options, const CameraIntrinsics& K, float z);

// Unit normals facing the camera, zero where the support crosses a discontinuity; the support
// radius of every pixel in *radius_px. A nonzero normal at pixel i means its four neighbours
// i ± r and i ± r·width (r = radius_px[i]) have depth on the same surface.
std::vector<Vec3f> DepthNormals(const DepthCloud& c, const NormalOptions& options,
                                const CameraIntrinsics& K, std::vector<int>* radius_px);

}  // namespace ngf::graspness::internal

#endif  // NGF_GRASPNESS_DEPTH_GEOMETRY_H_
