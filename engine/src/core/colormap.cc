#include "ngf/core/colormap.h"

#include <algorithm>
#include <cmath>

namespace ngf {

Rgb8 TurboColor(float t) {
  static constexpr uint8_t kAnchors[9][3] = {
      {48, 18, 59},   {67, 85, 202},  {62, 155, 254}, {27, 217, 210}, {98, 252, 108},
      {183, 243, 51}, {250, 186, 57}, {236, 96, 22},  {122, 4, 3},
  };
  if (std::isnan(t)) t = 0.0f;
  t = std::clamp(t, 0.0f, 1.0f) * 8.0f;
  const int i = std::min(static_cast<int>(t), 7);
  const float f = t - static_cast<float>(i);
  uint8_t rgb[3];
  for (int c = 0; c < 3; ++c) {
    const float v = kAnchors[i][c] + f * (kAnchors[i + 1][c] - kAnchors[i][c]);
    rgb[c] = static_cast<uint8_t>(std::lround(v));
  }
  return {rgb[0], rgb[1], rgb[2]};
}

}  // namespace ngf
