// A simulated robot for the loop's tests and the simulated episodes: it is wherever it was last
// sent (arrival is instantaneous) and records every command.
//
//   SimRobot robot({.start_pose = SE3::Translation({0.4, 0, 0.5}), .workspace_radius_m = 1.3});
//   robot.MoveLinear(target);           // TcpPose() == target afterwards
//   robot.history();                    // [{kMove, target, options}, …, {kGripper, closed}]
//
// Frames and units as in robot.h (T_B_E, metres). MoveLinear validates the request like every
// Robot (ValidateMoveRequest: InvalidArgument naming the field) and, with a workspace radius,
// refuses targets farther than it from the base origin with OutOfRange naming the target; a
// refused command changes nothing and is not recorded. FailNextCommand injects an error for
// the next MoveLinear or SetGripper (also not recorded), to test the caller's error paths.
//
// Thread safety: one thread at a time (as every Robot).
#ifndef NGF_BRIDGES_SIM_ROBOT_H_
#define NGF_BRIDGES_SIM_ROBOT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/bridges/robot.h"
#include "ngf/core/se3.h"

namespace ngf::bridges {

struct SimRobotConfig {
  SE3 start_pose = SE3::Translation(Vec3d(0.4, 0.0, 0.5));  // T_B_E at construction
  double workspace_radius_m = 0;  // reach around the base origin; 0 = unlimited
  bool start_gripper_closed = false;
};

struct SimRobotEvent {
  enum class Kind { kMove, kGripper };
  Kind kind = Kind::kMove;
  SE3 target;                   // kMove: the commanded T_B_E
  MoveOptions options;          // kMove
  double path_length_m = 0;     // kMove: straight-line distance from the previous pose
  double duration_s = 0;        // kMove: path_length_m / speed (the simulated motion time)
  bool gripper_closed = false;  // kGripper: the commanded state
};

class SimRobot : public Robot {
 public:
  explicit SimRobot(const SimRobotConfig& config = {});

  std::string kind() const override { return "sim"; }
  absl::StatusOr<SE3> TcpPose() override { return pose_; }
  absl::Status MoveLinear(const SE3& T_B_E, const MoveOptions& options = {}) override;
  absl::Status SetGripper(bool closed) override;

  // The accepted commands, oldest first.
  const std::vector<SimRobotEvent>& history() const { return history_; }
  // The targets of the accepted moves, oldest first.
  std::vector<SE3> targets() const;
  bool gripper_closed() const { return gripper_closed_; }
  // Total simulated motion time (s) of the accepted moves.
  double motion_time_s() const { return motion_time_s_; }
  // The next MoveLinear or SetGripper returns `status` (non-OK) and does nothing.
  void FailNextCommand(absl::Status status) { injected_ = std::move(status); }

 private:
  SimRobotConfig config_;
  SE3 pose_;
  bool gripper_closed_ = false;
  double motion_time_s_ = 0;
  std::vector<SimRobotEvent> history_;
  absl::Status injected_;
};

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_SIM_ROBOT_H_
