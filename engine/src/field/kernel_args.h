// Arguments of the field kernels (field_kernels.h) from the field's public types: the per-plane
// texel-coordinate maps of a plane set (the bilinear sampling contract of feature_planes.h),
// the plane widths and the head activation of a branch. Internal to the field module; not for
// the per-ISA kernel sources (it includes Eigen).
#ifndef NGF_SRC_FIELD_KERNEL_ARGS_H_
#define NGF_SRC_FIELD_KERNEL_ARGS_H_

#include <array>
#include <cstdint>

#include "field/kernels/field_kernels.h"
#include "ngf/core/bounds.h"
#include "ngf/field/feature_planes.h"
#include "ngf/field/field.h"

namespace ngf::field::internal {

inline std::array<PlaneMap, kPlanesPerSet> PlaneMaps(
    const Bounds3f& b, const std::array<PlaneShape, kPlanesPerSet>& shapes,
    const std::array<uint32_t, kPlanesPerSet>& offsets) {
  std::array<PlaneMap, kPlanesPerSet> maps;
  for (int p = 0; p < kPlanesPerSet; ++p) {
    const int axes = p % kPlanesPerLevel;
    const PlaneShape s = shapes[p];
    PlaneMap& m = maps[p];
    m.axis_u = PlaneAxisU(axes);
    m.axis_v = PlaneAxisV(axes);
    m.lo_u = b.min[m.axis_u];
    m.lo_v = b.min[m.axis_v];
    m.scale_u = (s.width - 1) / (static_cast<double>(b.max[m.axis_u]) - b.min[m.axis_u]);
    m.scale_v = (s.height - 1) / (static_cast<double>(b.max[m.axis_v]) - b.min[m.axis_v]);
    m.max_u = s.width - 1;
    m.max_v = s.height - 1;
    m.width = s.width;
    m.offset = offsets[p];
  }
  return maps;
}

inline std::array<PlaneMap, kPlanesPerSet> PlaneMaps(const FeaturePlanes& planes) {
  std::array<PlaneShape, kPlanesPerSet> shapes;
  std::array<uint32_t, kPlanesPerSet> offsets;
  for (int p = 0; p < kPlanesPerSet; ++p) {
    shapes[p] = planes.shape(p);
    offsets[p] = planes.plane_offset(p);
  }
  return PlaneMaps(planes.bounds_W(), shapes, offsets);
}

// Texels per row of each plane (the kernels' `width` arrays).
inline std::array<int, kPlanesPerSet> PlaneWidths(const FeaturePlanes& planes) {
  std::array<int, kPlanesPerSet> w;
  for (int p = 0; p < kPlanesPerSet; ++p) w[p] = planes.shape(p).width;
  return w;
}

// The head activation of a branch (field.h): tanh, sigmoid, none.
inline HeadActivation BranchActivation(int branch) {
  return branch == kGeometryBranch ? kTanh : (branch == kAppearanceBranch ? kLogistic : kIdentity);
}

}  // namespace ngf::field::internal

#endif  // NGF_SRC_FIELD_KERNEL_ARGS_H_
