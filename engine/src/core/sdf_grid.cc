#include "ngf/core/sdf_grid.h"

#include <charconv>
#include <cmath>

#include "ngf/core/status.h"

namespace ngf {

absl::Status SdfGrid::Validate() const {
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1 || dims[a] > kMaxSdfDim) {
      return InvalidArgument("SDF grid: dims[", a, "] = ", dims[a], " is outside [1, ", kMaxSdfDim,
                             "]");
    }
  }
  if (num_nodes() > kMaxSdfNodes) {
    return InvalidArgument("SDF grid: ", dims.x(), "x", dims.y(), "x", dims.z(), " = ", num_nodes(),
                           " nodes exceeds ", kMaxSdfNodes);
  }
  if (!origin.allFinite()) return InvalidArgument("SDF grid: origin is not finite");
  if (!(std::isfinite(dx) && dx > 0)) {
    return InvalidArgument("SDF grid: dx = ", dx, " must be finite and > 0");
  }
  if (values.size() != num_nodes()) {
    return InvalidArgument("SDF grid: ", values.size(), " values for ", num_nodes(), " nodes");
  }
  for (size_t n = 0; n < values.size(); ++n) {
    if (!std::isfinite(values[n])) {
      return InvalidArgument("SDF grid: value ", n, " = ", values[n], " is not finite");
    }
  }
  return absl::OkStatus();
}

double RoundToSdfText(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, 6);
  double out = v;
  std::from_chars(buf, r.ptr, out);
  return out;
}

}  // namespace ngf
