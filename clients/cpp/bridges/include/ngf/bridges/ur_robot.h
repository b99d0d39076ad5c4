// A Universal Robots arm (UR-10, CB3 or e-Series) as a Robot: state over RTDE (port 30004),
// motion and gripper as short URScript programs on the secondary interface (port 30002).
//
//   auto robot = UrRobot::Connect({.host = "192.168.1.10"});
//   NGF_ASSIGN_OR_RETURN(SE3 T_B_E, (*robot)->TcpPose());
//   NGF_RETURN_IF_ERROR((*robot)->MoveLinear(T_B_E * SE3::Translation({0, 0, 0.05})));
//
// Connect runs the RTDE handshake (protocol version 2, controller version, the output recipe
// UrOutputVariables() at frequency_hz, START), opens the script socket and waits for the first data
// package. A background thread then keeps the latest package (TCP pose, robot and safety mode,
// controller timestamp) and drains what the secondary interface streams back.
//
// Frames and units: poses are T_B_E, the controller's actual_TCP_pose in its base frame
// (metres; URScript p[x, y, z, rx, ry, rz] with a rotation vector in radians). The TCP offset is
// the one configured on the teach pendant.
//
// MoveLinear sends
//   def ngf_move():
//     movel(p[x,y,z,rx,ry,rz], a=<acceleration>, v=<speed>)
//   end
// and waits until the streamed pose is within the tolerances of the target. It does not trust
// the controller to reject bad targets: the request is validated first (finite, rigid, positive
// options: InvalidArgument naming the field), the target must lie within max_reach_m of the
// base origin (OutOfRange), speed and acceleration within their limits (InvalidArgument), and
// with require_normal_mode the robot must be RUNNING with safety mode NORMAL or REDUCED
// (FailedPrecondition) — a safety stop during the motion gives Aborted. Not there after
// timeout_s: DeadlineExceeded with the remaining distance. A lost or silent RTDE stream (no
// package for stale_timeout_s) or a closed script socket: Unavailable; the UrRobot is then
// unusable (Connect a new one).
//
// Why the script port rather than RTDE input registers: the alternative uploads one control
// program that loops on the controller, reads the target from input_double_register_0..5 and a
// command counter from an input_int_register (written by the client in RTDE 'U' packages) and
// acknowledges through output registers (what SDU's ur_rtde does). It has lower per-move latency
// and can stream servo targets, but it needs free registers (IN_USE when a fieldbus or another
// driver holds them), a program that must be re-uploaded after every protective stop or
// program interruption, and a handshake protocol of its own. The active-grasp loop issues a few
// coarse, independent moves (one per view), each of which a self-contained movel program does
// well; progress is observed through RTDE either way.
//
// Thread safety: the Robot methods are called by one thread at a time. TcpPose and State may be
// called from any thread (the latest state is guarded by a mutex shared with the reader).
#ifndef NGF_BRIDGES_UR_ROBOT_H_
#define NGF_BRIDGES_UR_ROBOT_H_

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "ngf/bridges/robot.h"
#include "ngf/bridges/rtde.h"
#include "ngf/bridges/ur_socket.h"
#include "ngf/core/se3.h"

namespace ngf::bridges {

// The output recipe UrRobot sets up: timestamp (DOUBLE), actual_TCP_pose (VECTOR6D),
// robot_mode (INT32), safety_mode (INT32), runtime_state (UINT32).
const std::vector<std::string>& UrOutputVariables();

inline constexpr int32_t kUrRobotModeRunning = 7;  // robot_mode ROBOT_MODE_RUNNING
inline constexpr int32_t kUrSafetyModeNormal = 1;  // safety_mode SAFETY_MODE_NORMAL
inline constexpr int32_t kUrSafetyModeReduced = 2;

struct UrRobotConfig {
  std::string host;  // controller address; required
  uint16_t rtde_port = 30004;
  uint16_t script_port = 30002;  // secondary interface (30001 primary, 30003 real-time)
  double frequency_hz = 125;     // RTDE output rate: ≤ 125 on CB3, ≤ 500 on e-Series
  // URScript bodies (one statement a line) of the gripper programs; the default drives a
  // gripper wired to tool digital output 0 (closed = True).
  std::string gripper_open_script = "set_tool_digital_out(0, False)\nsleep(0.5)";
  std::string gripper_close_script = "set_tool_digital_out(0, True)\nsleep(0.5)";
  double gripper_wait_s = 0.6;     // SetGripper returns this long after sending the program
  double connect_timeout_s = 5;    // each connection, and the first data package
  double io_timeout_s = 2;         // RTDE replies, socket writes
  double stale_timeout_s = 0.5;    // the latest package must be younger than this
  double max_reach_m = 1.3;        // UR-10 reach around the base origin; 0 disables
  double max_speed_m_per_s = 1.0;  // MoveOptions above these limits are refused
  double max_acceleration_m_per_s2 = 3.0;
  bool require_normal_mode = true;  // RUNNING and NORMAL/REDUCED safety to move
};

// The latest RTDE data package.
struct UrState {
  SE3 T_B_E;
  rtde::Vector6d tcp_pose{};  // as received: x, y, z, rx, ry, rz
  double timestamp_s = 0;     // controller time since its start
  int32_t robot_mode = -1;
  int32_t safety_mode = 0;
  uint32_t runtime_state = 0;
  uint64_t packages = 0;  // received since Connect
  std::chrono::steady_clock::time_point received;
};

class UrRobot : public Robot {
 public:
  static absl::StatusOr<std::unique_ptr<UrRobot>> Connect(const UrRobotConfig& config);
  ~UrRobot() override;  // stops the reader and closes both sockets

  std::string kind() const override { return "ur"; }
  absl::StatusOr<SE3> TcpPose() override;
  absl::Status MoveLinear(const SE3& T_B_E, const MoveOptions& options = {}) override;
  absl::Status SetGripper(bool closed) override;

  // The latest state; Unavailable when the stream is lost or stale.
  absl::StatusOr<UrState> State();
  const rtde::ControllerVersion& controller_version() const { return version_; }
  // Sends a complete URScript program (newline-terminated) on the script port.
  absl::Status SendScript(absl::string_view program);

 private:
  UrRobot(const UrRobotConfig& config, std::unique_ptr<rtde::RtdeClient> rtde,
          const rtde::Recipe& recipe, TcpSocket script);
  absl::Status Handshake();
  void ReaderLoop();
  absl::Status DecodeState(const rtde::DataPackage& package, UrState* state) const;
  // With mu_ held: the latest state, or why there is none.
  absl::StatusOr<UrState> StateLocked() const;
  absl::Status CheckMoveLimits(const SE3& T_B_E, const MoveOptions& options);
  absl::Status WaitUntilReached(const SE3& T_B_E, const MoveOptions& options);

  const UrRobotConfig config_;
  std::unique_ptr<rtde::RtdeClient> rtde_;
  rtde::Recipe recipe_;
  rtde::ControllerVersion version_;
  TcpSocket script_;

  mutable std::mutex mu_;
  std::condition_variable cv_;  // notified on every package and on errors
  bool has_state_ = false;      // guarded by mu_
  UrState state_;               // guarded by mu_
  absl::Status stream_error_;   // guarded by mu_; set once, the stream is then dead
  absl::Status script_error_;   // guarded by mu_

  std::atomic<bool> stop_{false};
  std::thread reader_;
};

// URScript number: fixed point with at most 6 decimals, trailing zeros dropped ("0.25", "-1",
// "0"). Non-finite values are the caller's error (validated before).
std::string FormatUrNumber(double value);
// "def <name>():\n" + every line of `body` indented by two spaces + "end\n".
std::string WrapUrScript(absl::string_view name, absl::string_view body);
// The MoveLinear program for T_B_E (see the file comment).
std::string MovelScript(const SE3& T_B_E, const MoveOptions& options);

// Rotation vector (axis × angle, angle in [0, π]) ↔ rotation matrix, accurate near 0 and π.
Vec3d RotationVectorFromMatrix(const Mat3d& R);
Mat3d RotationMatrixFromVector(const Vec3d& rotation_vector);
// T_B_E ↔ the URScript pose [x, y, z, rx, ry, rz]; InvalidArgument for non-finite entries.
rtde::Vector6d ToUrPose(const SE3& T_B_E);
absl::StatusOr<SE3> FromUrPose(const rtde::Vector6d& pose);

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_UR_ROBOT_H_
