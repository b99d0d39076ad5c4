// The colour map ngf uses for every scalar visualisation (depth and graspness
// PNGs, graspness-coloured meshes): a turbo-like rainbow, dark blue → blue →
// cyan → green → yellow → red → dark red, piecewise-linear through 9 anchors
// chosen by eye (not the published turbo table).
#ifndef NGF_CORE_COLORMAP_H_
#define NGF_CORE_COLORMAP_H_

#include "ngf/core/types.h"

namespace ngf {

// t is clamped to [0, 1]; NaN maps like 0.
Rgb8 TurboColor(float t);

}  // namespace ngf

#endif  // NGF_CORE_COLORMAP_H_
