// Graspness-inconsistency information gain of a candidate view (paper §3.3,
// Eq. 6; reference activengf_eslam.md §4): how much the graspness the field
// renders for the view, ĝ, disagrees with the pseudo-graspness g(d̂) the
// graspness network predicts from the field's rendered (pseudo-)depth d̂ of
// the same view. Views where they disagree most are where mapping the real
// view would change the field's graspness most.
//
// Both forms use the pixels with d̂ > 0 (the rendered-depth mask, not an
// object mask) and return NaN when there is none (a NaN never wins a
// selection):
//  - kBinarizedMean (the released code): mean over the mask of
//    |1[ĝ > T] − 1[g(d̂) > T]|, T = 0.1, in [0, 1].
//  - kEq6 (the paper): |Σ ĝ − Σ g(d̂)| over the mask, divided by the number
//    of pixels of the image so that views rendered at the same resolution
//    compare as Eq. 6 does and gains do not depend on the resolution.
//
// Thread safety: pure functions.
#ifndef NGF_PLANNING_INFORMATION_GAIN_H_
#define NGF_PLANNING_INFORMATION_GAIN_H_

#include <string>

#include "absl/status/statusor.h"
#include "ngf/core/image.h"

namespace ngf::planning {

enum class GainForm { kBinarizedMean, kEq6 };
const char* GainFormName(GainForm form);  // "binarized_mean", "eq6"
absl::StatusOr<GainForm> ParseGainForm(const std::string& name);

inline constexpr float kGraspnessBinaryThreshold = 0.1f;

// InvalidArgument when the three images are not one-channel images of the
// same size.
absl::StatusOr<double> GraspnessInconsistency(const DepthImage& rendered_depth_m,
                                              const FloatImage& rendered_graspness,
                                              const FloatImage& pseudo_graspness, GainForm form,
                                              float threshold = kGraspnessBinaryThreshold);

}  // namespace ngf::planning

#endif  // NGF_PLANNING_INFORMATION_GAIN_H_
