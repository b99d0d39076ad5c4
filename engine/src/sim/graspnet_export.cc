#include "ngf/sim/graspnet_export.h"

#include <set>

#include "ngf/core/status.h"

namespace ngf::sim {

io::GraspNetSceneMeta MakeGraspNetMeta(const SimWorld& world, const PerceptionSpace& space,
                                       const CameraIntrinsics& intrinsics) {
  io::GraspNetSceneMeta meta;
  meta.scene_id = world.scene().scene_id;
  meta.camera = "realsense";
  meta.intrinsics = intrinsics;
  meta.cam0_wrt_table = space.pose(0);
  const SE3 T_C0_W = space.pose(0).inverse();
  for (const SE3& T_W_Ci : space.poses()) meta.camera_poses.push_back(T_C0_W * T_W_Ci);
  for (const SceneObject& o : world.scene().objects) meta.object_ids.push_back(o.object_id);
  return meta;
}

std::vector<io::GraspNetObjectPose> ObjectPosesInCamera(const SimWorld& world, const SE3& T_W_C) {
  std::vector<io::GraspNetObjectPose> out;
  const SE3 T_C_W = T_W_C.inverse();
  for (const SceneObject& o : world.scene().objects) {
    io::GraspNetObjectPose p;
    p.object_id = o.object_id;
    const LibraryObject* obj = world.ObjectForGeometry(o.object_id + 1);
    if (obj != nullptr) {
      p.name = obj->info.name;
      p.path = obj->info.file;
    }
    p.T_C_O = T_C_W * o.T_W_O;
    out.push_back(std::move(p));
  }
  return out;
}

absl::Status ExportGraspNetScene(const SimWorld& world, const PerceptionSpace& space,
                                 const RgbdSensor& sensor, const std::string& root,
                                 const std::vector<int>& views,
                                 const std::function<void(int, int)>& progress) {
  std::vector<int> todo = views;
  if (todo.empty()) {
    for (int i = 0; i < space.size(); ++i) todo.push_back(i);
  }
  for (int v : todo) {
    if (v < 0 || v >= space.size()) {
      return OutOfRange("export view ", v, " out of range [0, ", space.size() - 1, "]");
    }
  }
  const io::GraspNetSceneMeta meta = MakeGraspNetMeta(world, space, sensor.config().intrinsics);
  NGF_ASSIGN_OR_RETURN(auto writer, io::GraspNetSceneWriter::Create(root, meta));
  // Every view's annotation (graspnetAPI reads view 0's object list); the rendered views get
  // theirs from WriteView below.
  const std::set<int> rendered(todo.begin(), todo.end());
  for (int v = 0; v < space.size(); ++v) {
    if (rendered.count(v) > 0) continue;
    NGF_RETURN_IF_ERROR(writer.WriteAnnotation(v, ObjectPosesInCamera(world, space.pose(v))));
  }
  int done = 0;
  for (int v : todo) {
    NGF_ASSIGN_OR_RETURN(RgbdFrame frame, sensor.Render(world, space.pose(v), v));
    io::GraspNetView view;
    view.rgb = std::move(frame.rgb);
    view.depth_m = std::move(frame.depth_m);
    view.label = std::move(frame.label);
    view.objects = ObjectPosesInCamera(world, space.pose(v));
    NGF_RETURN_IF_ERROR(writer.WriteView(v, view));
    if (progress) progress(++done, static_cast<int>(todo.size()));
  }
  return absl::OkStatus();
}

}  // namespace ngf::sim
