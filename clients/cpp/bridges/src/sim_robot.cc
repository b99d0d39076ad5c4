#include "ngf/bridges/sim_robot.h"

#include <utility>

#include "absl/strings/str_format.h"
#include "ngf/core/status.h"

namespace ngf::bridges {

SimRobot::SimRobot(const SimRobotConfig& config)
    : config_(config), pose_(config.start_pose), gripper_closed_(config.start_gripper_closed) {}

absl::Status SimRobot::MoveLinear(const SE3& T_B_E, const MoveOptions& options) {
  if (!injected_.ok()) return std::exchange(injected_, absl::OkStatus());
  NGF_RETURN_IF_ERROR(ValidateMoveRequest(T_B_E, options));
  const double reach = T_B_E.t().norm();
  if (config_.workspace_radius_m > 0 && reach > config_.workspace_radius_m) {
    return OutOfRange(absl::StrFormat(
        "MoveLinear target (%.4f, %.4f, %.4f) is %.4f m from the base, beyond the workspace "
        "radius %.4f m",
        T_B_E.t().x(), T_B_E.t().y(), T_B_E.t().z(), reach, config_.workspace_radius_m));
  }
  SimRobotEvent event;
  event.kind = SimRobotEvent::Kind::kMove;
  event.target = T_B_E;
  event.options = options;
  event.path_length_m = (T_B_E.t() - pose_.t()).norm();
  event.duration_s = event.path_length_m / options.speed_m_per_s;
  motion_time_s_ += event.duration_s;
  history_.push_back(event);
  pose_ = T_B_E;
  return absl::OkStatus();
}

absl::Status SimRobot::SetGripper(bool closed) {
  if (!injected_.ok()) return std::exchange(injected_, absl::OkStatus());
  SimRobotEvent event;
  event.kind = SimRobotEvent::Kind::kGripper;
  event.target = pose_;
  event.gripper_closed = closed;
  history_.push_back(event);
  gripper_closed_ = closed;
  return absl::OkStatus();
}

std::vector<SE3> SimRobot::targets() const {
  std::vector<SE3> out;
  for (const SimRobotEvent& e : history_) {
    if (e.kind == SimRobotEvent::Kind::kMove) out.push_back(e.target);
  }
  return out;
}

}  // namespace ngf::bridges
