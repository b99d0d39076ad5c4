#include "ngf/geometry/point_index.h"

#include <algorithm>
#include <cmath>

namespace ngf::geometry {

PointIndex::PointIndex(std::vector<Vec3f> points, float cell_size_m)
    : points_(std::move(points)), cell_(std::max(cell_size_m, 1e-6f)) {
  Bounds3f b;
  for (const Vec3f& p : points_) b.Extend(p);
  if (points_.empty()) b = Bounds3f(Vec3f::Zero(), Vec3f::Zero());
  origin_ = b.min;
  // Keep the grid at most ~4M cells by growing the cell if needed.
  for (;;) {
    const Vec3f n = (b.Size() / cell_).array().floor() + 1.0f;
    if (static_cast<double>(n.x()) * n.y() * n.z() <= 4.0e6) {
      nx_ = static_cast<int>(n.x());
      ny_ = static_cast<int>(n.y());
      nz_ = static_cast<int>(n.z());
      break;
    }
    cell_ *= 1.5f;
  }
  const size_t cells = static_cast<size_t>(nx_) * ny_ * nz_;
  std::vector<uint32_t> key(points_.size());
  cell_start_.assign(cells + 1, 0);
  for (size_t i = 0; i < points_.size(); ++i) {
    const Vec3f c = (points_[i] - origin_) / cell_;
    const int ix = std::clamp(static_cast<int>(c.x()), 0, nx_ - 1);
    const int iy = std::clamp(static_cast<int>(c.y()), 0, ny_ - 1);
    const int iz = std::clamp(static_cast<int>(c.z()), 0, nz_ - 1);
    key[i] = static_cast<uint32_t>(CellKey(ix, iy, iz));
    ++cell_start_[key[i] + 1];
  }
  for (size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  sorted_.resize(points_.size());
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < points_.size(); ++i) sorted_[fill[key[i]]++] = static_cast<uint32_t>(i);
}

int64_t PointIndex::CellKey(int ix, int iy, int iz) const {
  return (static_cast<int64_t>(iz) * ny_ + iy) * nx_ + ix;
}

int64_t PointIndex::Nearest(const Vec3f& q, float* distance, float max_distance) const {
  int64_t best = -1;
  float best_d2 = max_distance * max_distance;
  if (points_.empty()) {
    if (distance) *distance = std::numeric_limits<float>::infinity();
    return -1;
  }
  const Vec3f c = (q - origin_) / cell_;
  const int cx = static_cast<int>(std::floor(c.x()));
  const int cy = static_cast<int>(std::floor(c.y()));
  const int cz = static_cast<int>(std::floor(c.z()));
  // Rings of cells at Chebyshev distance r from q's cell; the first ring that
  // touches the grid is where the search starts.
  auto gap = [](int c, int n) { return c < 0 ? -c : (c >= n ? c - n + 1 : 0); };
  const int r0 = std::max({gap(cx, nx_), gap(cy, ny_), gap(cz, nz_)});
  const int r_max = r0 + std::max({nx_, ny_, nz_});
  auto scan_cell = [&](int x, int y, int z) {
    const int64_t k = CellKey(x, y, z);
    for (uint32_t s = cell_start_[k]; s < cell_start_[k + 1]; ++s) {
      const uint32_t i = sorted_[s];
      const float d2 = (points_[i] - q).squaredNorm();
      const bool better = best < 0 ? d2 <= best_d2 : (d2 < best_d2 || (d2 == best_d2 && i < best));
      if (better) {
        best_d2 = d2;
        best = i;
      }
    }
  };
  for (int r = r0; r <= r_max; ++r) {
    // Any point in ring r is at least (r − 1)·cell away from q.
    const float ring_min = std::max(0, r - 1) * cell_;
    if (ring_min * ring_min > best_d2) break;
    const int z0 = std::max(0, cz - r), z1 = std::min(nz_ - 1, cz + r);
    const int y0 = std::max(0, cy - r), y1 = std::min(ny_ - 1, cy + r);
    const int x0 = std::max(0, cx - r), x1 = std::min(nx_ - 1, cx + r);
    for (int z = z0; z <= z1; ++z) {
      for (int y = y0; y <= y1; ++y) {
        if (std::abs(z - cz) == r || std::abs(y - cy) == r) {
          for (int x = x0; x <= x1; ++x) scan_cell(x, y, z);
        } else {
          if (cx - r >= 0 && cx - r < nx_) scan_cell(cx - r, y, z);
          if (r > 0 && cx + r >= 0 && cx + r < nx_) scan_cell(cx + r, y, z);
        }
      }
    }
  }
  if (distance) *distance = best >= 0 ? std::sqrt(best_d2) : std::numeric_limits<float>::infinity();
  return best;
}

void PointIndex::WithinRadius(const Vec3f& q, float radius, std::vector<uint32_t>* out) const {
  if (points_.empty()) return;
  const Vec3f lo = (q.array() - radius - origin_.array()) / cell_;
  const Vec3f hi = (q.array() + radius - origin_.array()) / cell_;
  const int x0 = std::max(0, static_cast<int>(std::floor(lo.x())));
  const int y0 = std::max(0, static_cast<int>(std::floor(lo.y())));
  const int z0 = std::max(0, static_cast<int>(std::floor(lo.z())));
  const int x1 = std::min(nx_ - 1, static_cast<int>(std::floor(hi.x())));
  const int y1 = std::min(ny_ - 1, static_cast<int>(std::floor(hi.y())));
  const int z1 = std::min(nz_ - 1, static_cast<int>(std::floor(hi.z())));
  const float r2 = radius * radius;
  for (int z = z0; z <= z1; ++z) {
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const int64_t k = CellKey(x, y, z);
        for (uint32_t s = cell_start_[k]; s < cell_start_[k + 1]; ++s) {
          const uint32_t i = sorted_[s];
          if ((points_[i] - q).squaredNorm() <= r2) out->push_back(i);
        }
      }
    }
  }
}

int64_t NearestBruteForce(absl::Span<const Vec3f> points, const Vec3f& q, float* distance) {
  int64_t best = -1;
  float best_d2 = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i < points.size(); ++i) {
    const float d2 = (points[i] - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = static_cast<int64_t>(i);
    }
  }
  if (distance) *distance = std::sqrt(best_d2);
  return best;
}

}  // namespace ngf::geometry
