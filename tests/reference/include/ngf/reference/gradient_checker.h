// Checks analytic derivatives of a scalar loss against central finite differences, one
// parameter at a time, in the spirit of Ceres' GradientChecker: the one checker that every
// finite-difference test of ngf uses (field, renderer, losses, mapping tile losses).
//
//   GradientChecker check([&] { return Loss(); }, {.step = 1e-3, .abs_tol = 2e-3});
//   for (each parameter p with analytic derivative g) check.Check(&p, g, "name");
//   EXPECT_TRUE(check.status().ok()) << check.status();
//
// Check perturbs *param by ±step in place (and restores it) and compares
//   fd = (L(p + h) − L(p − h)) / (p₊ − p₋)
// over the steps actually representable in T (for float parameters the rounded p ± h, not 2h)
// with the analytic value: |fd − analytic| ≤ abs_tol + rel_tol·|analytic|. With kink_ratio > 0
// a second difference with step·kink_ratio tells a smooth parameter from one whose loss has a
// kink within ±step (a ReLU switching, a sample changing loss band): where the two differences
// disagree by more than a quarter of the tolerance the parameter is skipped and counted as a
// kink, and the check fails if more than max_kink_fraction of the parameters are kinks.
// The smaller-step difference is the one compared when both are computed.
//
// Not thread-safe; the loss callback must evaluate the loss at the current parameter values.
#ifndef NGF_REFERENCE_GRADIENT_CHECKER_H_
#define NGF_REFERENCE_GRADIENT_CHECKER_H_

#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace ngf::reference {

struct GradientCheckOptions {
  double step = 1e-3;
  double abs_tol = 1e-6;
  double rel_tol = 1e-6;
  double kink_ratio = 0;  // 0: the loss is smooth, no second difference
  double max_kink_fraction = 0.1;
  int min_checked = 1;  // fewer checked (non-kink) parameters fail the check
};

class GradientChecker {
 public:
  GradientChecker(std::function<double()> loss, GradientCheckOptions options);

  // Compares the derivative of the loss w.r.t. *param with `analytic`; false on a mismatch
  // (recorded with `what`). A kink counts as neither.
  bool Check(float* param, double analytic, const std::string& what);
  bool Check(double* param, double analytic, const std::string& what);

  int checked() const { return checked_; }
  int kinks() const { return kinks_; }
  int failures() const { return static_cast<int>(failures_.size()); }
  // OK, or what failed: the mismatches (the first few, with their values), too many kinks or
  // too few parameters checked.
  absl::Status status() const;

 private:
  template <typename T>
  bool CheckImpl(T* param, double analytic, const std::string& what);
  template <typename T>
  double Difference(T* param, double h);

  std::function<double()> loss_;
  GradientCheckOptions options_;
  int checked_ = 0, kinks_ = 0;
  double worst_ = 0;  // largest |fd − analytic| / tolerance among checked parameters
  std::vector<std::string> failures_;
};

}  // namespace ngf::reference

#endif  // NGF_REFERENCE_GRADIENT_CHECKER_H_
