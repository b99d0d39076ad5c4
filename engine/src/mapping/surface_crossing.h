// The field's surface along one rendered ray (internal to mapping).
#ifndef NGF_SRC_MAPPING_SURFACE_CROSSING_H_
#define NGF_SRC_MAPPING_SURFACE_CROSSING_H_

#include <cmath>
#include <limits>

namespace ngf::mapping::internal {

// Depth of the + → − crossing of the TSDF nearest `depth` along n ascending samples t with
// values sdf (linearly interpolated), or 0 when there is none. The nearest, because a stray
// crossing far in front (in space no view constrains) is not the surface.
inline float NearestSurfaceCrossing(const float* t, const float* sdf, int n, float depth) {
  float best = 0, best_gap = std::numeric_limits<float>::infinity();
  for (int i = 0; i + 1 < n; ++i) {
    if (sdf[i] > 0 && sdf[i + 1] <= 0) {
      const float a = sdf[i] / (sdf[i] - sdf[i + 1]);
      const float z = t[i] + a * (t[i + 1] - t[i]);
      if (std::abs(z - depth) < best_gap) {
        best_gap = std::abs(z - depth);
        best = z;
      }
    }
  }
  return best;
}

}  // namespace ngf::mapping::internal

#endif  // NGF_SRC_MAPPING_SURFACE_CROSSING_H_
