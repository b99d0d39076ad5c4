#include "ngf/bridges/replay_camera.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"

namespace ngf::bridges {
namespace {

absl::StatusOr<std::vector<int>> ResolveViews(const io::GraspNetSceneReader& reader,
                                              const std::string& dir, std::vector<int> views) {
  if (views.empty()) {
    for (int id = 0; id < reader.meta().num_views(); ++id) {
      if (reader.HasView(id)) views.push_back(id);
    }
    if (views.empty()) return NotFound(dir, ": no recorded views to replay (no depth/*.png)");
    return views;
  }
  for (int id : views) {
    if (!reader.HasView(id)) {
      return NotFound(dir, ": view ", id, " is not recorded (the scene has ",
                      reader.meta().num_views(), " camera poses; depth PNG missing?)");
    }
  }
  return views;
}

}  // namespace

ReplayCamera::ReplayCamera(io::GraspNetSceneReader reader, std::string dir, std::vector<int> views)
    : reader_(std::move(reader)), dir_(std::move(dir)), views_(std::move(views)) {}

absl::StatusOr<std::unique_ptr<ReplayCamera>> ReplayCamera::Open(const std::string& root,
                                                                 int scene_id,
                                                                 const std::string& camera,
                                                                 std::vector<int> views) {
  NGF_ASSIGN_OR_RETURN(io::GraspNetSceneReader reader,
                       io::GraspNetSceneReader::Open(root, scene_id, camera));
  const std::string dir = io::GraspNetCameraDir(root, scene_id, camera);
  NGF_ASSIGN_OR_RETURN(std::vector<int> resolved, ResolveViews(reader, dir, std::move(views)));
  return std::unique_ptr<ReplayCamera>(
      new ReplayCamera(std::move(reader), dir, std::move(resolved)));
}

absl::StatusOr<CapturedFrame> ReplayCamera::Capture(const SE3& /*T_W_C*/) {
  if (next_ >= static_cast<int>(views_.size())) {
    return OutOfRange(dir_, ": replay exhausted, all ", views_.size(), " views were replayed");
  }
  return Read(views_[next_++]);
}

absl::StatusOr<CapturedFrame> ReplayCamera::Read(int ann_id) const {
  NGF_ASSIGN_OR_RETURN(io::GraspNetView view, reader_.ReadView(ann_id));
  CapturedFrame out;
  out.frame.intrinsics = meta().intrinsics;
  out.frame.T_W_C = meta().T_W_C(ann_id);
  out.frame.depth_m = std::move(view.depth_m);
  out.frame.rgb = std::move(view.rgb);
  out.frame.label = std::move(view.label);
  out.has_pose = true;
  NGF_RETURN_IF_ERROR(Annotate(out.frame.Validate(), absl::StrCat(dir_, ": view ", ann_id)));
  return out;
}

}  // namespace ngf::bridges
