#include "ngf/planning/information_gain.h"

#include <cmath>
#include <limits>

#include "ngf/core/status.h"

namespace ngf::planning {

const char* GainFormName(GainForm form) {
  return form == GainForm::kEq6 ? "eq6" : "binarized_mean";
}

absl::StatusOr<GainForm> ParseGainForm(const std::string& name) {
  if (name == "binarized_mean") return GainForm::kBinarizedMean;
  if (name == "eq6") return GainForm::kEq6;
  return InvalidArgument("gain form must be binarized_mean or eq6, got '", name, "'");
}

absl::StatusOr<double> GraspnessInconsistency(const DepthImage& depth, const FloatImage& rendered,
                                              const FloatImage& pseudo, GainForm form,
                                              float threshold) {
  const int w = depth.width(), h = depth.height();
  for (const FloatImage* im : {&depth, &rendered, &pseudo}) {
    if (im->width() != w || im->height() != h || im->channels() != 1) {
      return InvalidArgument("graspness inconsistency: images must be one-channel ", w, "x", h,
                             ", got ", im->width(), "x", im->height(), "x", im->channels());
    }
  }
  size_t valid = 0;
  double sum_rendered = 0, sum_pseudo = 0, disagree = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (!(depth.at(u, v) > 0)) continue;
      ++valid;
      const float a = rendered.at(u, v), b = pseudo.at(u, v);
      sum_rendered += a;
      sum_pseudo += b;
      disagree += (a > threshold) != (b > threshold);
    }
  }
  if (valid == 0) return std::numeric_limits<double>::quiet_NaN();
  if (form == GainForm::kBinarizedMean) return disagree / static_cast<double>(valid);
  return std::fabs(sum_rendered - sum_pseudo) / (static_cast<double>(w) * h);
}

}  // namespace ngf::planning
