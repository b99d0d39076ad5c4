// Conversions between the engine's float-metre depth and the uint16-millimetre
// depth of PNG files, RealSense Z16 streams and GraspNet-1Billion (0 = invalid).
#ifndef NGF_CORE_DEPTH_UNITS_H_
#define NGF_CORE_DEPTH_UNITS_H_

#include <cmath>
#include <cstdint>

#include "ngf/core/image.h"

namespace ngf {

using DepthImageMm = Image<uint16_t>;

// Rounds to the nearest millimetre. Non-finite, non-positive and
// ≥ 65.5345 m depths become 0 (invalid).
inline uint16_t MetresToMm(float depth_m) {
  if (!(depth_m > 0.0f) || !std::isfinite(depth_m)) return 0;
  const float mm = std::round(depth_m * 1000.0f);
  if (mm >= 65535.5f) return 0;
  return static_cast<uint16_t>(mm);
}
inline float MmToMetres(uint16_t depth_mm) { return depth_mm * 1e-3f; }

DepthImageMm DepthToMm(const DepthImage& depth_m);
DepthImage DepthFromMm(const DepthImageMm& depth_mm);

}  // namespace ngf

#endif  // NGF_CORE_DEPTH_UNITS_H_
