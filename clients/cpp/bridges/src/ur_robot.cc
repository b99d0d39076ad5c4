#include "ngf/bridges/ur_robot.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "ngf/core/status.h"

namespace ngf::bridges {
namespace {

using Clock = std::chrono::steady_clock;

std::chrono::microseconds Seconds(double s) {
  return std::chrono::microseconds(static_cast<int64_t>(std::max(0.0, s) * 1e6));
}

const char* RobotModeName(int32_t mode) {
  static constexpr const char* kNames[] = {"DISCONNECTED", "CONFIRM_SAFETY", "BOOTING",
                                           "POWER_OFF",    "POWER_ON",       "IDLE",
                                           "BACKDRIVE",    "RUNNING",        "UPDATING_FIRMWARE"};
  if (mode == -1) return "NO_CONTROLLER";
  if (mode >= 0 && mode < 9) return kNames[mode];
  return "unknown";
}

const char* SafetyModeName(int32_t mode) {
  static constexpr const char* kNames[] = {"?",
                                           "NORMAL",
                                           "REDUCED",
                                           "PROTECTIVE_STOP",
                                           "RECOVERY",
                                           "SAFEGUARD_STOP",
                                           "SYSTEM_EMERGENCY_STOP",
                                           "ROBOT_EMERGENCY_STOP",
                                           "VIOLATION",
                                           "FAULT",
                                           "VALIDATE_JOINT_ID",
                                           "UNDEFINED_SAFETY_MODE"};
  if (mode >= 1 && mode < 12) return kNames[mode];
  return "unknown";
}

bool SafetyOk(int32_t mode) { return mode == kUrSafetyModeNormal || mode == kUrSafetyModeReduced; }

std::string Vec3String(const Vec3d& v) {
  return absl::StrFormat("(%.4f, %.4f, %.4f)", v.x(), v.y(), v.z());
}

}  // namespace

const std::vector<std::string>& UrOutputVariables() {
  static const auto* kNames = new std::vector<std::string>{
      "timestamp", "actual_TCP_pose", "robot_mode", "safety_mode", "runtime_state"};
  return *kNames;
}

std::string FormatUrNumber(double value) {
  std::string s = absl::StrFormat("%.6f", value);
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

std::string WrapUrScript(absl::string_view name, absl::string_view body) {
  std::string script = absl::StrCat("def ", name, "():\n");
  for (absl::string_view line : absl::StrSplit(body, '\n', absl::SkipWhitespace())) {
    absl::StrAppend(&script, "  ", line, "\n");
  }
  absl::StrAppend(&script, "end\n");
  return script;
}

std::string MovelScript(const SE3& T_B_E, const MoveOptions& options) {
  const rtde::Vector6d p = ToUrPose(T_B_E);
  std::vector<std::string> entries;
  for (double v : p) entries.push_back(FormatUrNumber(v));
  const std::string movel = absl::StrCat("movel(p[", absl::StrJoin(entries, ","),
                                         "], a=", FormatUrNumber(options.acceleration_m_per_s2),
                                         ", v=", FormatUrNumber(options.speed_m_per_s), ")");
  return WrapUrScript("ngf_move", movel);
}

Vec3d RotationVectorFromMatrix(const Mat3d& R) {
  Quatd q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // angle in [0, π]
  const double s = q.vec().norm();          // sin(θ/2)
  if (s < 1e-12) return 2.0 * q.vec();      // θ ≈ 2 sin(θ/2)
  const double angle = 2.0 * std::atan2(s, q.w());
  return q.vec() * (angle / s);
}

Mat3d RotationMatrixFromVector(const Vec3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  const double half = 0.5 * angle;
  // sin(θ/2)/θ with its Taylor series near 0.
  const double k = angle < 1e-6 ? 0.5 - angle * angle / 48.0 : std::sin(half) / angle;
  Quatd q(std::cos(half), k * rotation_vector.x(), k * rotation_vector.y(),
          k * rotation_vector.z());
  return q.normalized().toRotationMatrix();
}

rtde::Vector6d ToUrPose(const SE3& T_B_E) {
  const Vec3d r = RotationVectorFromMatrix(T_B_E.R());
  return {T_B_E.t().x(), T_B_E.t().y(), T_B_E.t().z(), r.x(), r.y(), r.z()};
}

absl::StatusOr<SE3> FromUrPose(const rtde::Vector6d& pose) {
  static constexpr const char* kNames[] = {"x", "y", "z", "rx", "ry", "rz"};
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(pose[i])) {
      return InvalidArgument("UR pose entry ", kNames[i], " is not finite: ", pose[i]);
    }
  }
  return SE3(RotationMatrixFromVector(Vec3d(pose[3], pose[4], pose[5])),
             Vec3d(pose[0], pose[1], pose[2]));
}

absl::StatusOr<std::unique_ptr<UrRobot>> UrRobot::Connect(const UrRobotConfig& config) {
  if (config.host.empty()) return InvalidArgument("UrRobotConfig.host is empty");
  if (!(config.stale_timeout_s > 0) || !(config.connect_timeout_s > 0)) {
    return InvalidArgument("UrRobotConfig timeouts must be > 0");
  }
  rtde::RtdeClientOptions options;
  options.io_timeout_s = config.io_timeout_s;
  NGF_ASSIGN_OR_RETURN(
      std::unique_ptr<rtde::RtdeClient> client,
      rtde::RtdeClient::Connect(config.host, config.rtde_port, config.connect_timeout_s, options));
  std::unique_ptr<UrRobot> robot(
      new UrRobot(config, std::move(client), rtde::Recipe{}, TcpSocket()));
  NGF_RETURN_IF_ERROR(robot->Handshake());
  absl::StatusOr<TcpSocket> script =
      TcpSocket::Connect(config.host, config.script_port, config.connect_timeout_s);
  if (!script.ok()) return Annotate(script.status(), "URScript port");
  robot->script_ = std::move(*script);
  robot->reader_ = std::thread([r = robot.get()] { r->ReaderLoop(); });
  std::unique_lock<std::mutex> lock(robot->mu_);
  const bool ready = robot->cv_.wait_for(lock, Seconds(config.connect_timeout_s), [&] {
    return robot->has_state_ || !robot->stream_error_.ok();
  });
  if (!robot->stream_error_.ok()) return robot->stream_error_;
  if (!ready) {
    return absl::DeadlineExceededError(
        absl::StrCat("no RTDE data package within ", config.connect_timeout_s, " s after START"));
  }
  lock.unlock();
  return robot;
}

UrRobot::UrRobot(const UrRobotConfig& config, std::unique_ptr<rtde::RtdeClient> rtde,
                 const rtde::Recipe& recipe, TcpSocket script)
    : config_(config), rtde_(std::move(rtde)), recipe_(recipe), script_(std::move(script)) {}

UrRobot::~UrRobot() {
  stop_ = true;
  if (reader_.joinable()) reader_.join();
}

absl::Status UrRobot::Handshake() {
  NGF_RETURN_IF_ERROR(rtde_->RequestProtocolVersion(rtde::kProtocolVersion));
  NGF_ASSIGN_OR_RETURN(version_, rtde_->GetControllerVersion());
  NGF_ASSIGN_OR_RETURN(recipe_, rtde_->SetupOutputs(UrOutputVariables(), config_.frequency_hz));
  const rtde::FieldType expected[] = {rtde::FieldType::kDouble, rtde::FieldType::kVector6d,
                                      rtde::FieldType::kInt32, rtde::FieldType::kInt32,
                                      rtde::FieldType::kUint32};
  for (size_t i = 0; i < recipe_.types.size(); ++i) {
    if (recipe_.types[i] != expected[i]) {
      return FailedPrecondition("RTDE variable '", recipe_.names[i], "' has type ",
                                rtde::FieldTypeName(recipe_.types[i]), ", expected ",
                                rtde::FieldTypeName(expected[i]));
    }
  }
  return rtde_->Start();
}

absl::Status UrRobot::DecodeState(const rtde::DataPackage& package, UrState* state) const {
  NGF_ASSIGN_OR_RETURN(state->timestamp_s, rtde::GetField<double>(recipe_, package, "timestamp"));
  NGF_ASSIGN_OR_RETURN(state->tcp_pose,
                       rtde::GetField<rtde::Vector6d>(recipe_, package, "actual_TCP_pose"));
  NGF_ASSIGN_OR_RETURN(state->robot_mode, rtde::GetField<int32_t>(recipe_, package, "robot_mode"));
  NGF_ASSIGN_OR_RETURN(state->safety_mode,
                       rtde::GetField<int32_t>(recipe_, package, "safety_mode"));
  NGF_ASSIGN_OR_RETURN(state->runtime_state,
                       rtde::GetField<uint32_t>(recipe_, package, "runtime_state"));
  absl::StatusOr<SE3> pose = FromUrPose(state->tcp_pose);
  if (!pose.ok()) return DataLoss("RTDE actual_TCP_pose: ", pose.status().message());
  state->T_B_E = *pose;
  state->received = Clock::now();
  return absl::OkStatus();
}

void UrRobot::ReaderLoop() {
  while (!stop_) {
    absl::StatusOr<rtde::DataPackage> package = rtde_->Receive(0.05);
    absl::Status status = package.status();
    UrState state;
    if (package.ok()) status = DecodeState(*package, &state);
    absl::Status drained = script_.DrainAvailable().status();
    std::lock_guard<std::mutex> lock(mu_);
    if (!drained.ok() && script_error_.ok()) {
      script_error_ =
          absl::UnavailableError(absl::StrCat("URScript connection lost: ", drained.message()));
    }
    if (absl::IsDeadlineExceeded(status)) continue;
    if (!status.ok()) {
      stream_error_ =
          absl::UnavailableError(absl::StrCat("RTDE connection lost: ", status.message()));
      cv_.notify_all();
      return;
    }
    state.packages = state_.packages + 1;
    state_ = state;
    has_state_ = true;
    cv_.notify_all();
  }
}

absl::StatusOr<UrState> UrRobot::StateLocked() const {
  if (!stream_error_.ok()) return stream_error_;
  if (!has_state_) return absl::UnavailableError("no RTDE data package received yet");
  const double age = std::chrono::duration<double>(Clock::now() - state_.received).count();
  if (age > config_.stale_timeout_s) {
    return absl::UnavailableError(absl::StrFormat(
        "the latest RTDE data package is %.3f s old (limit %.3f s): the stream stalled", age,
        config_.stale_timeout_s));
  }
  return state_;
}

absl::StatusOr<UrState> UrRobot::State() {
  std::lock_guard<std::mutex> lock(mu_);
  return StateLocked();
}

absl::StatusOr<SE3> UrRobot::TcpPose() {
  NGF_ASSIGN_OR_RETURN(const UrState state, State());
  return state.T_B_E;
}

absl::Status UrRobot::SendScript(absl::string_view program) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!script_error_.ok()) return script_error_;
  }
  absl::Status sent = script_.WriteAll(program, config_.io_timeout_s);
  if (!sent.ok()) {
    return absl::UnavailableError(absl::StrCat("sending URScript: ", sent.message()));
  }
  return absl::OkStatus();
}

absl::Status UrRobot::CheckMoveLimits(const SE3& T_B_E, const MoveOptions& options) {
  NGF_RETURN_IF_ERROR(ValidateMoveRequest(T_B_E, options));
  if (config_.max_reach_m > 0 && T_B_E.t().norm() > config_.max_reach_m) {
    return OutOfRange("MoveLinear target ", Vec3String(T_B_E.t()), " is ", T_B_E.t().norm(),
                      " m from the base, beyond max_reach_m ", config_.max_reach_m);
  }
  if (options.speed_m_per_s > config_.max_speed_m_per_s) {
    return InvalidArgument("options.speed_m_per_s ", options.speed_m_per_s,
                           " exceeds max_speed_m_per_s ", config_.max_speed_m_per_s);
  }
  if (options.acceleration_m_per_s2 > config_.max_acceleration_m_per_s2) {
    return InvalidArgument("options.acceleration_m_per_s2 ", options.acceleration_m_per_s2,
                           " exceeds max_acceleration_m_per_s2 ",
                           config_.max_acceleration_m_per_s2);
  }
  NGF_ASSIGN_OR_RETURN(const UrState state, State());
  if (config_.require_normal_mode &&
      (state.robot_mode != kUrRobotModeRunning || !SafetyOk(state.safety_mode))) {
    return FailedPrecondition("the robot cannot move: robot_mode ", state.robot_mode, " (",
                              RobotModeName(state.robot_mode), "), safety_mode ", state.safety_mode,
                              " (", SafetyModeName(state.safety_mode), ")");
  }
  return absl::OkStatus();
}

absl::Status UrRobot::MoveLinear(const SE3& T_B_E, const MoveOptions& options) {
  NGF_RETURN_IF_ERROR(CheckMoveLimits(T_B_E, options));
  NGF_RETURN_IF_ERROR(SendScript(MovelScript(T_B_E, options)));
  return WaitUntilReached(T_B_E, options);
}

absl::Status UrRobot::WaitUntilReached(const SE3& T_B_E, const MoveOptions& options) {
  const Clock::time_point deadline = Clock::now() + Seconds(options.timeout_s);
  std::unique_lock<std::mutex> lock(mu_);
  double position_error = 0, rotation_error = 0;
  while (true) {
    NGF_ASSIGN_OR_RETURN(const UrState state, StateLocked());
    position_error = (state.T_B_E.t() - T_B_E.t()).norm();
    rotation_error = RotationAngleBetween(state.T_B_E.R(), T_B_E.R());
    if (position_error <= options.position_tolerance_m &&
        rotation_error <= options.rotation_tolerance_rad) {
      return absl::OkStatus();
    }
    if (config_.require_normal_mode && !SafetyOk(state.safety_mode)) {
      return absl::AbortedError(absl::StrFormat(
          "MoveLinear stopped by safety_mode %d (%s) %.4f m and %.4f rad from the target",
          state.safety_mode, SafetyModeName(state.safety_mode), position_error, rotation_error));
    }
    if (!script_error_.ok()) return script_error_;
    if (Clock::now() >= deadline) break;
    // Wake on the next package, or at the deadline, or when the stream goes stale.
    const auto wake = std::min(deadline, Clock::now() + Seconds(config_.stale_timeout_s));
    const uint64_t seen = state.packages;
    cv_.wait_until(lock, wake, [&] { return state_.packages != seen || !stream_error_.ok(); });
  }
  return absl::DeadlineExceededError(absl::StrFormat(
      "MoveLinear did not reach the target %s within %g s: still %.4f m and %.4f rad away "
      "(tolerances %g m, %g rad)",
      Vec3String(T_B_E.t()), options.timeout_s, position_error, rotation_error,
      options.position_tolerance_m, options.rotation_tolerance_rad));
}

absl::Status UrRobot::SetGripper(bool closed) {
  const std::string& body = closed ? config_.gripper_close_script : config_.gripper_open_script;
  NGF_RETURN_IF_ERROR(SendScript(WrapUrScript("ngf_gripper", body)));
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait_for(lock, Seconds(config_.gripper_wait_s), [&] { return !stream_error_.ok(); });
  if (!stream_error_.ok()) return stream_error_;
  return script_error_;
}

}  // namespace ngf::bridges
