// The reference farthest-point sampling: for every candidate, its distance to the chosen set is
// recomputed from scratch each step (O(N · k²)), with the same distance, first sample and tie
// rule as geometry::FarthestPointSample, which tests compare with it bit for bit.
#ifndef NGF_REFERENCE_FARTHEST_POINT_H_
#define NGF_REFERENCE_FARTHEST_POINT_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ngf/core/types.h"

namespace ngf::reference {

// Indices of min(k, N) samples (fewer when the points have fewer distinct positions);
// `first` must be a valid index when N > 0.
// `n` points uniform in a tabletop box (x, y in ±0.3 m, z in [0, 0.2] m), seeded: the clouds
// the FPS tests and benchmarks sample.
std::vector<Vec3f> RandomTabletopCloud(size_t n, uint64_t seed);

std::vector<uint32_t> FarthestPointSampleReference(const std::vector<Vec3f>& points, int k,
                                                   uint32_t first = 0);

}  // namespace ngf::reference

#endif  // NGF_REFERENCE_FARTHEST_POINT_H_
