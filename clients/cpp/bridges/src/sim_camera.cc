#include "ngf/bridges/sim_camera.h"

#include <utility>

#include "ngf/core/status.h"

namespace ngf::bridges {

SimCamera::SimCamera(std::shared_ptr<const sim::SimWorld> world, sim::SensorConfig config)
    : world_(std::move(world)), sensor_(config) {}

absl::StatusOr<CapturedFrame> SimCamera::Capture(const SE3& T_W_C) {
  const uint64_t seed = next_frame_seed_++;
  if (world_ == nullptr) return FailedPrecondition("SimCamera has no world to render");
  CapturedFrame out;
  NGF_ASSIGN_OR_RETURN(out.frame, sensor_.Render(*world_, T_W_C, seed));
  out.frame.T_W_C = T_W_C;
  out.has_pose = false;
  return out;
}

}  // namespace ngf::bridges
