#include "ngf/planning/ranking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "ngf/core/status.h"

namespace ngf::planning {

std::vector<double> AverageRanks(absl::Span<const double> values) {
  const size_t n = values.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto key = [&](size_t i) {
    return std::isnan(values[i]) ? -std::numeric_limits<double>::infinity() : values[i];
  };
  auto less = [&](size_t a, size_t b) {
    const bool na = std::isnan(values[a]), nb = std::isnan(values[b]);
    if (na != nb) return na;  // NaN first (lowest)
    return key(a) < key(b);
  };
  std::stable_sort(order.begin(), order.end(), less);
  std::vector<double> ranks(n);
  for (size_t i = 0; i < n;) {
    size_t j = i + 1;
    while (j < n && !less(order[i], order[j]) && !less(order[j], order[i])) ++j;
    const double average = 0.5 * static_cast<double>(i + 1 + j);  // ranks i+1 .. j
    for (size_t k = i; k < j; ++k) ranks[order[k]] = average;
    i = j;
  }
  return ranks;
}

absl::StatusOr<double> SpearmanRho(absl::Span<const double> a, absl::Span<const double> b) {
  if (a.size() != b.size() || a.size() < 2) {
    return InvalidArgument("Spearman rho needs two equally long lists of ≥ 2 values, got ",
                           a.size(), " and ", b.size());
  }
  const std::vector<double> ra = AverageRanks(a), rb = AverageRanks(b);
  const double n = static_cast<double>(a.size());
  const double mean = (n + 1) / 2;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (ra[i] - mean) * (rb[i] - mean);
    saa += (ra[i] - mean) * (ra[i] - mean);
    sbb += (rb[i] - mean) * (rb[i] - mean);
  }
  if (saa == 0 || sbb == 0) return std::numeric_limits<double>::quiet_NaN();
  return sab / std::sqrt(saa * sbb);
}

}  // namespace ngf::planning
