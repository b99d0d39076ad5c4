// Rank statistics for comparing how two scorings order the same candidates (the fast and the
// dense planner renders, policies against each other).
#ifndef NGF_PLANNING_RANKING_H_
#define NGF_PLANNING_RANKING_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace ngf::planning {

// Ranks 1..n of `values` ascending, ties sharing their average rank; NaN ranks below every
// number (NaN values tie with each other).
std::vector<double> AverageRanks(absl::Span<const double> values);

// Spearman's ρ: the Pearson correlation of the average ranks, in [−1, 1]. InvalidArgument for
// spans of different sizes or fewer than 2 values; NaN when either side has all values tied.
absl::StatusOr<double> SpearmanRho(absl::Span<const double> a, absl::Span<const double> b);

}  // namespace ngf::planning

#endif  // NGF_PLANNING_RANKING_H_
