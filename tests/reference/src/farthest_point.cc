#include "ngf/reference/farthest_point.h"

#include <algorithm>
#include <limits>

#include "ngf/core/random.h"
#include "ngf/geometry/farthest_point.h"

namespace ngf::reference {

std::vector<Vec3f> RandomTabletopCloud(size_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Vec3f> p(n);
  for (Vec3f& x : p) {
    x = Vec3f(static_cast<float>(rng.Uniform(-0.3, 0.3)),
              static_cast<float>(rng.Uniform(-0.3, 0.3)),
              static_cast<float>(rng.Uniform(0.0, 0.2)));
  }
  return p;
}

std::vector<uint32_t> FarthestPointSampleReference(const std::vector<Vec3f>& points, int k,
                                                   uint32_t first) {
  std::vector<uint32_t> samples;
  if (points.empty() || k <= 0) return samples;
  samples.push_back(first);
  const size_t want = std::min(points.size(), static_cast<size_t>(k));
  while (samples.size() < want) {
    float best = -1.0f;
    uint32_t best_index = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      float nearest = std::numeric_limits<float>::infinity();
      for (uint32_t s : samples) {
        nearest = std::min(nearest, geometry::FpsDistance2(points[i], points[s]));
      }
      if (nearest > best) {
        best = nearest;
        best_index = static_cast<uint32_t>(i);
      }
    }
    if (!(best > 0)) break;
    samples.push_back(best_index);
  }
  return samples;
}

}  // namespace ngf::reference
