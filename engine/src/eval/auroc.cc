#include "ngf/eval/auroc.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace ngf::eval {

double Auroc(absl::Span<const float> scores, absl::Span<const uint8_t> positive) {
  const size_t n = std::min(scores.size(), positive.size());
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(),
            [&](uint32_t a, uint32_t b) { return scores[a] < scores[b]; });
  // Sum of the (1-based, tie-averaged) ranks of the positives.
  double rank_sum = 0;
  uint64_t pos = 0;
  for (size_t i = 0; i < n;) {
    size_t j = i;
    uint64_t pos_in_run = 0;
    while (j < n && scores[order[j]] == scores[order[i]]) pos_in_run += positive[order[j++]] != 0;
    const double mean_rank = 0.5 * (static_cast<double>(i + 1) + static_cast<double>(j));
    rank_sum += mean_rank * static_cast<double>(pos_in_run);
    pos += pos_in_run;
    i = j;
  }
  const uint64_t neg = n - pos;
  if (pos == 0 || neg == 0) return std::numeric_limits<double>::quiet_NaN();
  const double p = static_cast<double>(pos);
  return (rank_sum - p * (p + 1) / 2) / (p * static_cast<double>(neg));
}

}  // namespace ngf::eval
