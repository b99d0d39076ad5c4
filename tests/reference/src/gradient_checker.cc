#include "ngf/reference/gradient_checker.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace ngf::reference {

GradientChecker::GradientChecker(std::function<double()> loss, GradientCheckOptions options)
    : loss_(std::move(loss)), options_(options) {}

template <typename T>
double GradientChecker::Difference(T* param, double h) {
  const T saved = *param;
  *param = static_cast<T>(saved + h);
  const double up = static_cast<double>(*param);
  const double lp = loss_();
  *param = static_cast<T>(saved - h);
  const double down = static_cast<double>(*param);
  const double lm = loss_();
  *param = saved;
  return (lp - lm) / (up - down);
}

template <typename T>
bool GradientChecker::CheckImpl(T* param, double analytic, const std::string& what) {
  const double tol = options_.abs_tol + options_.rel_tol * std::abs(analytic);
  double fd = Difference(param, options_.step);
  if (options_.kink_ratio > 0) {
    const double fd_small = Difference(param, options_.step * options_.kink_ratio);
    if (!(std::abs(fd - fd_small) <= tol / 4)) {
      ++kinks_;
      return true;
    }
    fd = fd_small;
  }
  ++checked_;
  const double err = std::abs(fd - analytic);
  worst_ = std::max(worst_, err / tol);
  if (err <= tol) return true;
  failures_.push_back(absl::StrCat(what, ": finite difference ", fd, " vs analytic ", analytic,
                                   " (|diff| ", err, " > tolerance ", tol, ")"));
  return false;
}

bool GradientChecker::Check(float* param, double analytic, const std::string& what) {
  return CheckImpl(param, analytic, what);
}
bool GradientChecker::Check(double* param, double analytic, const std::string& what) {
  return CheckImpl(param, analytic, what);
}

absl::Status GradientChecker::status() const {
  std::vector<std::string> problems;
  if (!failures_.empty()) {
    std::vector<std::string> first(failures_.begin(),
                                   failures_.begin() + std::min<size_t>(5, failures_.size()));
    problems.push_back(absl::StrCat(failures_.size(), " of ", checked_,
                                    " parameters differ from finite differences; ",
                                    absl::StrJoin(first, "; ")));
  }
  const int total = checked_ + kinks_;
  if (total > 0 && kinks_ > options_.max_kink_fraction * total) {
    problems.push_back(absl::StrCat(kinks_, " of ", total,
                                    " parameters have a kink within the step (more than ",
                                    options_.max_kink_fraction * 100, "%)"));
  }
  if (checked_ < options_.min_checked) {
    problems.push_back(
        absl::StrCat("only ", checked_, " parameters checked (want ", options_.min_checked, ")"));
  }
  if (problems.empty()) return absl::OkStatus();
  return absl::FailedPreconditionError(absl::StrJoin(problems, "; "));
}

}  // namespace ngf::reference
