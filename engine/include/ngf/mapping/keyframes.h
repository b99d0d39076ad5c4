// Keyframes of the online mapper and the training-window selection
// (ActiveNGF `keyframe_selection_overlap`, activengf_eslam.md §2).
//
// Every observed view becomes a keyframe holding its frame and its graspness
// target. The window of an iteration block is: the current frame, the last two
// keyframes before it, and up to `max_random` earlier keyframes chosen at
// random among those that overlap the current view — a keyframe overlaps when
// at least one of 50 random current-frame points (8 per ray on
// [0.8·D, D + 0.5 m]) projects inside it with a 20 px margin, in front of it.
#ifndef NGF_MAPPING_KEYFRAMES_H_
#define NGF_MAPPING_KEYFRAMES_H_

#include <vector>

#include "ngf/core/image.h"
#include "ngf/core/random.h"
#include "ngf/core/rgbd_frame.h"

namespace ngf::mapping {

struct Keyframe {
  RgbdFrame frame;
  FloatImage graspness;  // target, same size as the depth (empty = no graspness training)
};

// Indices into `keyframes` (the current frame is keyframes.back()).
std::vector<int> SelectWindow(const std::vector<Keyframe>& keyframes, int max_random, Rng* rng);

}  // namespace ngf::mapping

#endif  // NGF_MAPPING_KEYFRAMES_H_
