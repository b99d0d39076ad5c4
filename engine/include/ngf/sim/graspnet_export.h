// Exports a simulated scene as a GraspNet-1Billion folder that graspnetAPI's
// GraspNetEval reads as it reads the dataset:
//   scenes/scene_XXXX/realsense/: the scene-level files and annotation XMLs
//     of all perception-space views (graspnetAPI takes the object list from
//     view 0's), and the images of the chosen views rendered with the sensor;
//   models/NNN/: the object models (sim/graspnet_models.h).
// The export is read back by io::GraspNetSceneReader like the real dataset.
#ifndef NGF_SIM_GRASPNET_EXPORT_H_
#define NGF_SIM_GRASPNET_EXPORT_H_

#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "ngf/io/graspnet_scene.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/sim_world.h"

namespace ngf::sim {

// The scene meta a GraspNet folder of this simulated scene holds:
// camera_poses[i] = T_C0_Ci, cam0_wrt_table = T_W_C0 of the perception space.
io::GraspNetSceneMeta MakeGraspNetMeta(const SimWorld& world, const PerceptionSpace& space,
                                       const CameraIntrinsics& intrinsics);

// Per-view object poses T_Ci_O of the scene's objects for camera pose T_W_C.
std::vector<io::GraspNetObjectPose> ObjectPosesInCamera(const SimWorld& world, const SE3& T_W_C);

// Writes the annotations of every view and renders and writes the images of
// `views` (all when empty) under `root`. `progress`, if set, is called after
// each rendered view with (done, total).
absl::Status ExportGraspNetScene(const SimWorld& world, const PerceptionSpace& space,
                                 const RgbdSensor& sensor, const std::string& root,
                                 const std::vector<int>& views,
                                 const std::function<void(int, int)>& progress = nullptr);

}  // namespace ngf::sim

#endif  // NGF_SIM_GRASPNET_EXPORT_H_
