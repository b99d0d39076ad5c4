// Keyframes of the online mapper and the training-window selection
// (ActiveNGF `keyframe_selection_overlap`, activengf_eslam.md §2).
//
// Every observed view becomes a keyframe holding its depth, colour, pose and
// graspness target. The window of an iteration block is: the current frame, the last two
// keyframes before it, and up to `max_random` earlier keyframes chosen at
// random among those that overlap the current view — a keyframe overlaps when
// at least one of 50 random current-frame points (8 per ray on
// [0.8·D, D + 0.5 m]) projects inside it with a 20 px margin, in front of it.
#ifndef NGF_MAPPING_KEYFRAMES_H_
#define NGF_MAPPING_KEYFRAMES_H_

#include <vector>

#include "ngf/core/image.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/random.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/core/se3.h"

namespace ngf::mapping {

// Unit of the stored keyframe depth: 0.25 mm, so uint16 covers 0–16.38 m with
// a rounding error of at most 0.125 mm (well below sensor noise).
inline constexpr float kKeyframeDepthUnit_m = 0.00025f;

// What training reads from an observed view, stored compactly: 7 bytes per
// pixel (depth and graspness target as uint16, colour as RGB8) instead of the
// frame's 12, e.g. 1.6 MB per 640×360 view.
struct Keyframe {
  CameraIntrinsics intrinsics;
  SE3 T_W_C;
  Image<uint16_t> depth_q;      // round(z-depth / kKeyframeDepthUnit_m); 0 = no depth
  ColorImage rgb;               // may be empty (no colour training)
  Image<uint16_t> graspness_q;  // round(target · 65535); empty = no graspness training

  // Compacts a frame (already validated) and its graspness target (empty, or
  // the frame's size with values in [0, 1]). Depth beyond 16.38 m, far outside
  // any field box, is stored as "no depth"; labels are not kept.
  static Keyframe FromFrame(const RgbdFrame& frame, const FloatImage& graspness);

  float depth_m(int u, int v) const { return depth_q.at(u, v) * kKeyframeDepthUnit_m; }
  float graspness(int u, int v) const { return graspness_q.at(u, v) * (1.0f / 65535.0f); }
  bool has_graspness() const { return !graspness_q.empty(); }
  size_t bytes() const {
    return 2 * depth_q.vector().size() + rgb.vector().size() + 2 * graspness_q.vector().size();
  }
};

// Which keyframes observed a point: those whose camera sees it inside the image at a pixel
// with depth D and no more than `behind_m` behind that measured surface (z ≤ D + behind_m
// along the camera axis). The view planners' notion of "observed space" (close-loop's known
// voxels, ActiveNeRF's prior variance). Holds the keyframes by reference: they must outlive it
// and not change. Thread safety: Count is const and may run concurrently.
class ObservationCounter {
 public:
  ObservationCounter(const std::vector<Keyframe>& keyframes, float behind_m);
  int Count(const Vec3d& p_W) const;
  int num_keyframes() const { return static_cast<int>(keyframes_.size()); }

 private:
  const std::vector<Keyframe>& keyframes_;
  std::vector<SE3> T_C_W_;
  float behind_m_;
};

// Indices into `keyframes` (the current frame is keyframes.back()).
std::vector<int> SelectWindow(const std::vector<Keyframe>& keyframes, int max_random, Rng* rng);

}  // namespace ngf::mapping

#endif  // NGF_MAPPING_KEYFRAMES_H_
