// A simulated RGB-D camera: the engine's sensor model (ngf/sim/rgbd_sensor.h) rendering a
// SimWorld from wherever the loop says the camera is.
//
// Capture(T_W_C) renders depth (metres, 0 = invalid), colour and labels at T_W_C with the
// configured SensorConfig (intrinsics, noise). The noise realisation of a capture is
// RgbdSensor::Render's `frame_seed` = next_frame_seed(), which starts at 0 (or the value set
// with set_next_frame_seed) and grows by one per Capture call, failed or not, so a sequence of
// captures is reproducible. The frame carries T_W_C as given; has_pose is false (the loop
// knows the pose) and timestamp_s is 0.
//
// Ownership: shares the immutable world. Thread safety: one thread at a time (Camera); the
// world may be shared with other threads.
#ifndef NGF_BRIDGES_SIM_CAMERA_H_
#define NGF_BRIDGES_SIM_CAMERA_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "ngf/bridges/camera.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/sim_world.h"

namespace ngf::bridges {

class SimCamera : public Camera {
 public:
  // A null world makes every Capture fail (FailedPrecondition).
  SimCamera(std::shared_ptr<const sim::SimWorld> world, sim::SensorConfig config);

  std::string kind() const override { return "sim"; }
  // Errors: FailedPrecondition without a world; those of RgbdSensor::Render.
  absl::StatusOr<CapturedFrame> Capture(const SE3& T_W_C) override;

  const sim::RgbdSensor& sensor() const { return sensor_; }
  const CameraIntrinsics& intrinsics() const { return sensor_.config().intrinsics; }
  uint64_t next_frame_seed() const { return next_frame_seed_; }
  void set_next_frame_seed(uint64_t seed) { next_frame_seed_ = seed; }

 private:
  std::shared_ptr<const sim::SimWorld> world_;
  sim::RgbdSensor sensor_;
  uint64_t next_frame_seed_ = 0;
};

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_SIM_CAMERA_H_
