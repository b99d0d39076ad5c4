// The robot interface of the active-grasp loop: a 6-DoF arm with a parallel-jaw gripper.
//
// Frames: B = the robot's base frame, E = its tool centre point (TCP). Poses are T_B_E
// (metres, rotation as SE3). The loop converts to the table frame W with a configured T_W_B
// and to the camera with the hand-eye transform T_E_C; a Robot knows neither.
//
// Implementations: SimRobot (sim_robot.h, instantaneous, records its motion) and UrRobot
// (ur_robot.h, a Universal Robots arm over RTDE + URScript).
//
// Errors: a target that is not a finite rigid transform, or options that are not positive and
// finite, give InvalidArgument naming the field (ValidateMoveRequest); a target outside the
// robot's workspace gives OutOfRange; a lost connection gives Unavailable.
//
// Thread safety: a Robot is used by one thread at a time.
#ifndef NGF_BRIDGES_ROBOT_H_
#define NGF_BRIDGES_ROBOT_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/core/se3.h"

namespace ngf::bridges {

struct MoveOptions {
  double speed_m_per_s = 0.25;           // tool speed (URScript movel v)
  double acceleration_m_per_s2 = 1.2;    // tool acceleration (movel a)
  double position_tolerance_m = 0.002;   // reached when within this…
  double rotation_tolerance_rad = 0.02;  // …and this of the target
  double timeout_s = 30;                 // DeadlineExceeded after this
};

class Robot {
 public:
  virtual ~Robot() = default;
  // "sim", "ur".
  virtual std::string kind() const = 0;
  // The actual TCP pose now.
  virtual absl::StatusOr<SE3> TcpPose() = 0;
  // Moves the TCP in a straight line to T_B_E and returns once it is there within the
  // tolerances (DeadlineExceeded after timeout_s, with how far it still was).
  virtual absl::Status MoveLinear(const SE3& T_B_E, const MoveOptions& options = {}) = 0;
  // Opens or closes the gripper and waits for it.
  virtual absl::Status SetGripper(bool closed) = 0;
};

// Checks a MoveLinear request: every entry of T_B_E finite, R orthonormal with det +1 (within
// 1e-6), and every option positive and finite. InvalidArgument naming the field otherwise
// ("T_B_E.t[1] is not finite: nan", "options.speed_m_per_s is -1, must be > 0").
absl::Status ValidateMoveRequest(const SE3& T_B_E, const MoveOptions& options);

// The angle (radians, in [0, π]) of the rotation that takes R_a to R_b.
double RotationAngleBetween(const Mat3d& R_a, const Mat3d& R_b);

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_ROBOT_H_
