// Area under the ROC curve of scores against binary labels (issue 12's graspness quality: the
// ground truth above 0.1 is the positive class). The Mann–Whitney statistic: the probability
// that a random positive scores above a random negative, ties counting one half. Computed by one
// sort, O(n log n); the O(n_pos · n_neg) pair count is the reference in the tests.
#ifndef NGF_EVAL_AUROC_H_
#define NGF_EVAL_AUROC_H_

#include <cstdint>
#include <vector>

#include "absl/types/span.h"

namespace ngf::eval {

// NaN when there are no positives or no negatives; scores and labels of equal length (the
// shorter length is used otherwise). Non-finite scores are not allowed.
double Auroc(absl::Span<const float> scores, absl::Span<const uint8_t> positive);

}  // namespace ngf::eval

#endif  // NGF_EVAL_AUROC_H_
