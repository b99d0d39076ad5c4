// Nearest-neighbour queries over a fixed point set with a uniform hash grid.
// Exact: the search grows ring by ring until no closer point can exist.
// Immutable after construction; queries are const and thread-safe.
#ifndef NGF_GEOMETRY_POINT_INDEX_H_
#define NGF_GEOMETRY_POINT_INDEX_H_

#include <cstdint>
#include <limits>
#include <vector>

#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/types.h"

namespace ngf::geometry {

class PointIndex {
 public:
  // `cell_size_m` > 0: about the typical point spacing works well.
  PointIndex(std::vector<Vec3f> points, float cell_size_m);

  size_t size() const { return points_.size(); }
  const std::vector<Vec3f>& points() const { return points_; }
  // Index of the nearest point within max_distance (−1 if none); `distance`
  // receives its distance when non-null. Ties: the lowest index.
  int64_t Nearest(const Vec3f& q, float* distance = nullptr,
                  float max_distance = std::numeric_limits<float>::infinity()) const;
  // Indices of all points within `radius` of q (unordered), appended to `out`.
  void WithinRadius(const Vec3f& q, float radius, std::vector<uint32_t>* out) const;

 private:
  int64_t CellKey(int ix, int iy, int iz) const;
  std::vector<Vec3f> points_;
  float cell_;
  Vec3f origin_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<uint32_t> cell_start_;  // CSR over cells, size nx·ny·nz + 1
  std::vector<uint32_t> sorted_;      // point indices grouped by cell
};

// Reference for tests: brute force over all points (same tie rule).
int64_t NearestBruteForce(absl::Span<const Vec3f> points, const Vec3f& q, float* distance);

}  // namespace ngf::geometry

#endif  // NGF_GEOMETRY_POINT_INDEX_H_
