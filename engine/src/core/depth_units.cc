#include "ngf/core/depth_units.h"

namespace ngf {

DepthImageMm DepthToMm(const DepthImage& depth_m) {
  DepthImageMm out(depth_m.width(), depth_m.height(), 1);
  const float* src = depth_m.data();
  uint16_t* dst = out.data();
  for (size_t i = 0; i < depth_m.num_pixels(); ++i) dst[i] = MetresToMm(src[i]);
  return out;
}

DepthImage DepthFromMm(const DepthImageMm& depth_mm) {
  DepthImage out(depth_mm.width(), depth_mm.height(), 1);
  const uint16_t* src = depth_mm.data();
  float* dst = out.data();
  for (size_t i = 0; i < depth_mm.num_pixels(); ++i) dst[i] = MmToMetres(src[i]);
  return out;
}

}  // namespace ngf
