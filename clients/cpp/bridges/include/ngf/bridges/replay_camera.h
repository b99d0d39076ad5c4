// A camera that replays a recorded GraspNet-1Billion scene folder (ngf/io/graspnet_scene.h):
// the real dataset (camera "realsense" or "kinect") or a simulated export of ngf's.
//
//   auto camera = ReplayCamera::Open(root, 100, "realsense", {0, 64, 128});
//   while (auto captured = camera->Capture(pose)) { ... }  // OutOfRange after the last view
//
// Each Capture returns the next view of the list with the recording's own pose: has_pose =
// true, frame.T_W_C = cam0_wrt_table · camera_poses[ann_id] (table frame W), depth in metres
// (0 = invalid), colour, labels, and the scene's intrinsics. The pose passed to Capture is
// ignored. After the last view Capture returns OutOfRange saying how many views were replayed
// (and keeps doing so).
//
// Ownership: reads the files on each Capture (nothing is cached). Thread safety: one thread at
// a time (Camera).
#ifndef NGF_BRIDGES_REPLAY_CAMERA_H_
#define NGF_BRIDGES_REPLAY_CAMERA_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/bridges/camera.h"
#include "ngf/io/graspnet_scene.h"

namespace ngf::bridges {

class ReplayCamera : public Camera {
 public:
  // Opens <root>/scenes/scene_XXXX/<camera> (errors of GraspNetSceneReader::Open, which name
  // the folder or file). `views` are ann ids replayed in that order (repeats allowed); each
  // must be recorded (its depth PNG present), else NotFound naming the view and the folder.
  // Empty `views` = every recorded view, ascending; NotFound when there is none.
  static absl::StatusOr<std::unique_ptr<ReplayCamera>> Open(const std::string& root, int scene_id,
                                                            const std::string& camera = "realsense",
                                                            std::vector<int> views = {});

  std::string kind() const override { return "replay"; }
  // The next view (see above); errors of GraspNetSceneReader::ReadView and RgbdFrame::Validate
  // name the file. A failed view is skipped by the next call.
  absl::StatusOr<CapturedFrame> Capture(const SE3& T_W_C) override;

  const io::GraspNetSceneMeta& meta() const { return reader_.meta(); }
  const std::vector<int>& views() const { return views_; }
  // Views returned (or failed) so far.
  int replayed() const { return next_; }
  int remaining() const { return static_cast<int>(views_.size()) - next_; }

 private:
  ReplayCamera(io::GraspNetSceneReader reader, std::string dir, std::vector<int> views);
  absl::StatusOr<CapturedFrame> Read(int ann_id) const;

  io::GraspNetSceneReader reader_;
  std::string dir_;
  std::vector<int> views_;
  int next_ = 0;
};

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_REPLAY_CAMERA_H_
