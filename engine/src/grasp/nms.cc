#include "ngf/grasp/nms.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace ngf::grasp {
namespace {

// The distance kernels are out of line so that the fast and the reference NMS
// run the very same machine code (no call-site-dependent FMA contraction or
// vectorisation): identical inputs give bit-identical distances.
[[gnu::noinline]] double TranslationDistanceRaw(const double* a, const double* b) {
  const double dx = a[0] - b[0];
  const double dy = a[1] - b[1];
  const double dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// `a`, `b`: 9 entries of 3x3 matrices in the same storage order (trace(A·Bᵀ)
// is the sum of the element-wise products, independent of the order).
[[gnu::noinline]] double RotationDistanceRaw(const double* a, const double* b) {
  double tr = 0.0;
  for (int k = 0; k < 9; ++k) tr += a[k] * b[k];
  const double c = std::clamp((tr - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

bool Suppresses(const Grasp& a, const Grasp& b, const NmsOptions& o) {
  return TranslationDistanceRaw(a.t.data(), b.t.data()) < o.translation_thresh_m &&
         RotationDistanceRaw(a.R.data(), b.R.data()) < o.rotation_thresh_rad;
}

struct Cell {
  int64_t x, y, z;
  friend auto operator<=>(const Cell&, const Cell&) = default;
};

// Cells further than this (in cell units) from the origin could suffer from
// rounding in floor(t / cell); such inputs fall back to the reference.
constexpr double kMaxCellCoordinate = 1e9;

}  // namespace

double TranslationDistance(const Vec3d& a, const Vec3d& b) {
  return TranslationDistanceRaw(a.data(), b.data());
}

double RotationDistance(const Mat3d& A, const Mat3d& B) {
  return RotationDistanceRaw(A.data(), B.data());
}

std::vector<size_t> GraspNmsScoreOrder(const GraspGroup& grasps) {
  // graspnms.cpp's arg_value records and array_gt comparison, sorted by the same std::sort.
  struct ArgValue {
    unsigned int arg;
    double score;
  };
  std::vector<ArgValue> records;
  records.reserve(grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    records.push_back({static_cast<unsigned int>(i), grasps[i].score});
  }
  std::sort(records.begin(), records.end(),
            [](ArgValue a, ArgValue b) { return a.score > b.score; });
  std::vector<size_t> order;
  order.reserve(records.size());
  for (const ArgValue& r : records) order.push_back(r.arg);
  return order;
}

namespace {
std::vector<size_t> NmsOrder(const GraspGroup& grasps, const NmsOptions& options) {
  return options.tie_order == TieOrder::kGraspNms ? GraspNmsScoreOrder(grasps)
                                                  : grasps.ScoreOrder();
}
}  // namespace

std::vector<size_t> PoseNmsIndicesBruteForce(const GraspGroup& grasps, const NmsOptions& options) {
  const std::vector<size_t> order = NmsOrder(grasps, options);
  const size_t n = order.size();
  std::vector<bool> removed(n, false);
  std::vector<size_t> kept;
  for (size_t i = 0; i < n; ++i) {
    if (removed[i]) continue;
    kept.push_back(order[i]);
    const Grasp& gi = grasps[order[i]];
    for (size_t j = i + 1; j < n; ++j) {
      if (!removed[j] && Suppresses(gi, grasps[order[j]], options)) removed[j] = true;
    }
  }
  return kept;
}

std::vector<size_t> PoseNmsIndices(const GraspGroup& grasps, const NmsOptions& options) {
  const double thresh = options.translation_thresh_m;
  // No pair can satisfy "distance < thresh" (also catches NaN thresholds).
  if (!(thresh > 0.0) || !(options.rotation_thresh_rad > 0.0)) return NmsOrder(grasps, options);

  const std::vector<size_t> order = NmsOrder(grasps, options);
  const size_t n = order.size();
  if (n >= UINT32_MAX) return PoseNmsIndicesBruteForce(grasps, options);
  // Slightly larger than the threshold so that every pair closer than it lies
  // in neighbouring cells despite rounding.
  const double cell_size = std::isfinite(thresh) ? thresh * (1.0 + 1e-6) : 0.0;

  // Translations and rotations in score order, contiguous.
  std::vector<std::array<double, 3>> t(n);
  std::vector<std::array<double, 9>> R(n);
  std::vector<uint8_t> in_grid(n, 0);
  struct Entry {
    Cell cell;
    uint32_t rank;  // position in `order`
  };
  std::vector<Entry> entries;
  entries.reserve(n);
  for (size_t r = 0; r < n; ++r) {
    const Grasp& g = grasps[order[r]];
    std::copy(g.t.data(), g.t.data() + 3, t[r].begin());
    std::copy(g.R.data(), g.R.data() + 9, R[r].begin());
    // Non-finite translations are at distance inf/NaN from everything: they
    // never suppress and are never suppressed, so they stay out of the grid.
    if (!g.t.allFinite()) continue;
    Cell c{0, 0, 0};
    if (cell_size > 0.0) {
      const Vec3d f = (g.t / cell_size).array().floor();
      if (f.cwiseAbs().maxCoeff() > kMaxCellCoordinate) {
        return PoseNmsIndicesBruteForce(grasps, options);
      }
      c = Cell{static_cast<int64_t>(f.x()), static_cast<int64_t>(f.y()),
               static_cast<int64_t>(f.z())};
    }
    in_grid[r] = 1;
    entries.push_back({c, static_cast<uint32_t>(r)});
  }

  // CSR grid: unique cells (sorted) and, per cell, member ranks ascending.
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    if (a.cell != b.cell) return a.cell < b.cell;
    return a.rank < b.rank;
  });
  std::vector<Cell> cells;
  std::vector<uint32_t> cell_begin;
  std::vector<uint32_t> members(entries.size());
  std::vector<Cell> rank_cell(n);
  for (size_t k = 0; k < entries.size(); ++k) {
    if (k == 0 || entries[k].cell != entries[k - 1].cell) {
      cells.push_back(entries[k].cell);
      cell_begin.push_back(static_cast<uint32_t>(k));
    }
    members[k] = entries[k].rank;
    rank_cell[entries[k].rank] = entries[k].cell;
  }
  cell_begin.push_back(static_cast<uint32_t>(entries.size()));

  // thresh² with a relative margin of 1e-9 (inf when thresh is inf); disabled
  // (inf) for absurdly small thresholds where squares lose relative precision.
  double far_sq = thresh * thresh * (1.0 + 1e-9);
  if (far_sq < 1e-200) far_sq = std::numeric_limits<double>::infinity();
  std::vector<uint8_t> removed(n, 0);
  std::vector<size_t> kept;
  for (size_t i = 0; i < n; ++i) {
    if (removed[i]) continue;
    kept.push_back(order[i]);
    if (!in_grid[i]) continue;
    const Cell ci = rank_cell[i];
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const Cell nb{ci.x + dx, ci.y + dy, ci.z + dz};
          const auto it = std::lower_bound(cells.begin(), cells.end(), nb);
          if (it == cells.end() || *it != nb) continue;
          const size_t c = static_cast<size_t>(it - cells.begin());
          // Members are ascending: start after rank i.
          const auto first =
              std::upper_bound(members.begin() + cell_begin[c], members.begin() + cell_begin[c + 1],
                               static_cast<uint32_t>(i));
          for (auto m = first; m != members.begin() + cell_begin[c + 1]; ++m) {
            const uint32_t j = *m;
            if (removed[j]) continue;
            // Cheap conservative reject: clearly farther than the threshold
            // (the relative margin absorbs any rounding difference to the
            // exact kernel, so the result cannot change).
            const double ex = t[i][0] - t[j][0], ey = t[i][1] - t[j][1], ez = t[i][2] - t[j][2];
            if (ex * ex + ey * ey + ez * ez > far_sq) continue;
            if (TranslationDistanceRaw(t[i].data(), t[j].data()) < thresh &&
                RotationDistanceRaw(R[i].data(), R[j].data()) < options.rotation_thresh_rad) {
              removed[j] = 1;
            }
          }
        }
      }
    }
  }
  return kept;
}

GraspGroup PoseNms(const GraspGroup& grasps, const NmsOptions& options) {
  return grasps.Subset(PoseNmsIndices(grasps, options));
}

GraspGroup PoseNmsBruteForce(const GraspGroup& grasps, const NmsOptions& options) {
  return grasps.Subset(PoseNmsIndicesBruteForce(grasps, options));
}

}  // namespace ngf::grasp
