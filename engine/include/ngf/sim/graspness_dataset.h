// Training data of the view-graspness network (issue 12, `ngf dataset`): for views of a
// simulated scene, the network's input channels from the noisy sensor depth
// (graspness/model_input.h) and the ground-truth per-pixel graspness of the same view rendered
// without noise (raw point graspness and per-frame normalised, GSNet's target) with the object
// mask.
//
// One folder per scene, every file NPY (C order, little-endian):
//   inputs.npy         float32 (V, kGraspnessInputChannels, H, W)
//   graspness_raw.npy  float32 (V, H, W)   point graspness of the nearest label point
//   graspness.npy      float32 (V, H, W)   min–max normalised per view over the mask
//   mask.npy           uint8   (V, H, W)   1 on objects (where graspness is defined)
//   views.npy          int32   (V,)        perception-space view indices
//   T_W_C.npy          float64 (V, 4, 4)   camera poses in the table frame
//   camK.npy           float64 (3, 3)      intrinsics at (W, H)
//   done               written last: the folder is complete (a rerun skips it)
// Deterministic: the sensor noise of view v uses frame seed v.
#ifndef NGF_SIM_GRASPNESS_DATASET_H_
#define NGF_SIM_GRASPNESS_DATASET_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "ngf/core/intrinsics.h"
#include "ngf/sim/ground_truth.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/sim_world.h"

namespace ngf::sim {

// `count` views of a perception space of `space_size`, evenly spaced and shifted by the scene
// id so that scenes see different views. Distinct; sorted.
std::vector<int> DatasetViews(int scene_id, int count, int space_size);

// True when `dir` holds a complete scene (its `done` marker).
bool DatasetSceneComplete(const std::string& dir);

// Renders and writes one scene's views into `dir` (created). The sensor is the RealSense model
// at `intrinsics` with noise (`noise` false: the clean depth as input too).
absl::Status WriteGraspnessDatasetScene(const SimWorld& world, const SceneGroundTruth& truth,
                                        const PerceptionSpace& space, const std::vector<int>& views,
                                        const CameraIntrinsics& intrinsics, bool noise,
                                        const std::string& dir);

}  // namespace ngf::sim

#endif  // NGF_SIM_GRASPNESS_DATASET_H_
