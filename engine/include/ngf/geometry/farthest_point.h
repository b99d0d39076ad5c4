// Farthest-point sampling (FPS) of a point set: the paper's seed selection for grasp detection
// (Eq. 7: graspness-thresholded surface points thinned to 1024 well-spread seeds).
//
// Greedy: the first sample is `first`; each next sample is the point whose squared distance to
// the samples chosen so far is largest (the lowest index on a tie). Distances are float, computed
// as FpsDistance2 (dx² + dy² + dz², in that order), so the fast path and the reference in
// ngf_reference (tests/reference/farthest_point.h) choose the same points bit for bit.
// Cost O(N · k); the fast path splits the points over TBB tasks (deterministic: the reduction
// breaks ties by index). Thread-safe; allocates O(N).
#ifndef NGF_GEOMETRY_FARTHEST_POINT_H_
#define NGF_GEOMETRY_FARTHEST_POINT_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/types.h"

namespace ngf::geometry {

inline float FpsDistance2(const Vec3f& a, const Vec3f& b) {
  const float dx = a.x() - b.x(), dy = a.y() - b.y(), dz = a.z() - b.z();
  return dx * dx + dy * dy + dz * dz;
}

// Indices into `points_W` of min(k, N) samples, in the order chosen. InvalidArgument for k < 0,
// `first` outside [0, N) when N > 0, or a non-finite point (naming its index). Empty for N = 0
// or k = 0.
absl::StatusOr<std::vector<uint32_t>> FarthestPointSample(absl::Span<const Vec3f> points_W, int k,
                                                          uint32_t first = 0);

}  // namespace ngf::geometry

#endif  // NGF_GEOMETRY_FARTHEST_POINT_H_
