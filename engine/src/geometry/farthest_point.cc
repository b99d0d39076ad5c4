#include "ngf/geometry/farthest_point.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "ngf/core/status.h"

namespace ngf::geometry {
namespace {

// The farthest point so far: largest distance, lowest index on a tie.
struct Farthest {
  float d2 = -1.0f;
  uint32_t index = 0;
  static Farthest Better(const Farthest& a, const Farthest& b) {
    return (a.d2 > b.d2 || (a.d2 == b.d2 && a.index < b.index)) ? a : b;
  }
};

// Lowers min_d2[i] to the distance to `q` over [begin, end) and returns the farthest of them.
Farthest UpdateRange(absl::Span<const Vec3f> points, const Vec3f& q, float* min_d2, size_t begin,
                     size_t end, Farthest best) {
  for (size_t i = begin; i < end; ++i) {
    const float d2 = std::min(min_d2[i], FpsDistance2(points[i], q));
    min_d2[i] = d2;
    if (d2 > best.d2) best = {d2, static_cast<uint32_t>(i)};
  }
  return best;
}

// Below this many points one task does the whole update (a TBB round trip per sample would
// cost more than it saves).
constexpr size_t kParallelPoints = 32768;
constexpr size_t kGrain = 8192;

}  // namespace

absl::StatusOr<std::vector<uint32_t>> FarthestPointSample(absl::Span<const Vec3f> points_W, int k,
                                                          uint32_t first) {
  const size_t n = points_W.size();
  if (k < 0) return InvalidArgument("farthest-point sampling: k=", k, " must be >= 0");
  if (n > std::numeric_limits<uint32_t>::max()) {
    return InvalidArgument("farthest-point sampling: ", n, " points, more than 2^32 - 1");
  }
  std::vector<uint32_t> samples;
  if (n == 0 || k == 0) return samples;
  if (first >= n) {
    return InvalidArgument("farthest-point sampling: first=", first, " outside [0, ", n, ")");
  }
  for (size_t i = 0; i < n; ++i) {
    if (!points_W[i].allFinite()) {
      return InvalidArgument("farthest-point sampling: point ", i, " is not finite");
    }
  }
  const size_t want = std::min(n, static_cast<size_t>(k));
  samples.reserve(want);
  samples.push_back(first);
  std::vector<float> min_d2(n, std::numeric_limits<float>::infinity());
  float* d = min_d2.data();
  while (samples.size() < want) {
    const Vec3f q = points_W[samples.back()];
    Farthest best;
    if (n < kParallelPoints) {
      best = UpdateRange(points_W, q, d, 0, n, Farthest{});
    } else {
      best = tbb::parallel_reduce(
          tbb::blocked_range<size_t>(0, n, kGrain), Farthest{},
          [&](const tbb::blocked_range<size_t>& r, Farthest b) {
            return UpdateRange(points_W, q, d, r.begin(), r.end(), b);
          },
          Farthest::Better);
    }
    if (!(best.d2 > 0)) break;  // every point coincides with a sample: no more distinct ones
    samples.push_back(best.index);
  }
  return samples;
}

}  // namespace ngf::geometry
