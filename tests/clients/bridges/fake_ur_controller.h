// A test-only fake Universal Robots controller on 127.0.0.1: an RTDE server (handshake, recipe
// setup, START/PAUSE, data packages at the requested frequency) and a URScript "secondary" port
// that records the programs it receives, executes movel(p[...], a=..., v=...) by moving its
// simulated TCP linearly at speed v (rotation interpolated along with it) and
// set_tool_digital_out(0, b) by setting its digital output. Options inject faults: a refused
// protocol version, NOT_FOUND variables, a dropped or stalled stream, malformed packages, a
// target never reached, a safety mode.
//
// Header-only (the test CMake globs only *_test.cc). Both ports are ephemeral (bind to port 0).
// Thread safety: every public method may be called from any thread.
#ifndef NGF_TESTS_CLIENTS_BRIDGES_FAKE_UR_CONTROLLER_H_
#define NGF_TESTS_CLIENTS_BRIDGES_FAKE_UR_CONTROLLER_H_

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "ngf/bridges/rtde.h"
#include "ngf/bridges/ur_robot.h"
#include "ngf/bridges/ur_socket.h"
#include "ngf/core/se3.h"

namespace ngf::bridges::testing {

struct FakeUrOptions {
  // The TCP pose at start: tool pointing down (π about x) at (0.4, -0.1, 0.3).
  SE3 start_pose = SE3((Mat3d() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished(), Vec3d(0.4, -0.1, 0.3));
  bool refuse_protocol_version = false;
  std::string not_found_variable;  // reported NOT_FOUND by the output setup
  std::string in_use_variable;     // reported IN_USE by the input setup
  bool ignore_requests = false;    // never reply to anything
  bool text_message_before_replies = false;
  int drop_after_packages = -1;       // close the RTDE connection after this many packages
  int stall_after_packages = -1;      // stop streaming (connection stays open)
  int malformed_after_packages = -1;  // then send a header with malformed_size and stop
  uint16_t malformed_size = 2;
  int unknown_recipe_after_packages = -1;  // then send a package with recipe id 9
  bool never_reach = false;                // movel stops halfway
  double rotation_speed_rad_per_s = 1.0;
  int32_t robot_mode = 7;   // RUNNING
  int32_t safety_mode = 1;  // NORMAL
  rtde::ControllerVersion version{5, 11, 1, 108};
};

class FakeUrController {
 public:
  explicit FakeUrController(FakeUrOptions options = {})
      : options_(std::move(options)), pose_(options_.start_pose) {
    rtde_listener_ = Listen(&rtde_port_);
    script_listener_ = Listen(&script_port_);
    rtde_thread_ = std::thread([this] { AcceptLoop(rtde_listener_, true); });
    script_thread_ = std::thread([this] { AcceptLoop(script_listener_, false); });
  }
  ~FakeUrController() {
    stop_ = true;
    rtde_thread_.join();
    script_thread_.join();
    if (rtde_listener_ >= 0) ::close(rtde_listener_);
    if (script_listener_ >= 0) ::close(script_listener_);
  }

  uint16_t rtde_port() const { return rtde_port_; }
  uint16_t script_port() const { return script_port_; }
  UrRobotConfig RobotConfig() const {
    UrRobotConfig config;
    config.host = "127.0.0.1";
    config.rtde_port = rtde_port_;
    config.script_port = script_port_;
    config.connect_timeout_s = 2;
    config.gripper_wait_s = 0.05;
    return config;
  }

  std::vector<std::string> scripts() const {
    std::lock_guard<std::mutex> lock(mu_);
    return scripts_;
  }
  // Waits until at least n programs arrived.
  bool WaitForScripts(size_t n, double timeout_s) const {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < deadline) {
      if (scripts().size() >= n) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return scripts().size() >= n;
  }
  SE3 tcp_pose() const {
    std::lock_guard<std::mutex> lock(mu_);
    return pose_;
  }
  void set_tcp_pose(const SE3& pose) {
    std::lock_guard<std::mutex> lock(mu_);
    pose_ = pose;
    moving_ = false;
  }
  void set_safety_mode(int32_t mode) {
    std::lock_guard<std::mutex> lock(mu_);
    options_.safety_mode = mode;
  }
  bool digital_out0() const {
    std::lock_guard<std::mutex> lock(mu_);
    return digital_out0_;
  }
  int packages_sent() const { return packages_sent_; }
  std::vector<std::string> output_names() const {
    std::lock_guard<std::mutex> lock(mu_);
    return output_names_;
  }
  double output_frequency_hz() const {
    std::lock_guard<std::mutex> lock(mu_);
    return output_frequency_hz_;
  }
  int requested_version() const { return requested_version_; }

 private:
  using Clock = std::chrono::steady_clock;

  static int Listen(uint16_t* port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    socklen_t len = sizeof(addr);
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 ||
        ::listen(fd, 4) != 0 || ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len)) {
      std::abort();  // test environment broken
    }
    *port = ntohs(addr.sin_port);
    return fd;
  }

  void AcceptLoop(int listener, bool rtde) {
    while (!stop_) {
      pollfd p{listener, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const int fd = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd < 0) continue;
      if (rtde) {
        ServeRtde(TcpSocket(fd));
      } else {
        ServeScript(TcpSocket(fd));
      }
    }
  }

  // --- RTDE ---------------------------------------------------------------------------------

  static const std::map<std::string, rtde::FieldType>& VariableTypes() {
    using rtde::FieldType;
    static const auto* kTypes =
        new std::map<std::string, FieldType>{{"timestamp", FieldType::kDouble},
                                             {"actual_TCP_pose", FieldType::kVector6d},
                                             {"actual_q", FieldType::kVector6d},
                                             {"robot_mode", FieldType::kInt32},
                                             {"safety_mode", FieldType::kInt32},
                                             {"runtime_state", FieldType::kUint32},
                                             {"speed_scaling", FieldType::kDouble},
                                             {"actual_digital_output_bits", FieldType::kUint64},
                                             {"input_double_register_24", FieldType::kDouble},
                                             {"input_int_register_24", FieldType::kInt32}};
    return *kTypes;
  }
  static bool Known(const std::string& name) { return VariableTypes().count(name) > 0; }
  static rtde::FieldType TypeOfVariable(const std::string& name) {
    return VariableTypes().at(name);
  }

  std::string SetupReply(uint8_t id, absl::string_view names_csv, bool outputs) {
    std::vector<std::string> names = absl::StrSplit(names_csv, ',');
    std::vector<std::string> types;
    std::lock_guard<std::mutex> lock(mu_);
    for (const std::string& name : names) {
      if (outputs && name == options_.not_found_variable) {
        types.push_back("NOT_FOUND");
      } else if (!outputs && name == options_.in_use_variable) {
        types.push_back("IN_USE");
      } else if (!Known(name)) {
        types.push_back("NOT_FOUND");
      } else {
        types.push_back(std::string(rtde::FieldTypeName(TypeOfVariable(name))));
      }
    }
    if (outputs) {
      output_recipe_ = rtde::Recipe{id, names, {}};
      for (const std::string& name : names) {
        output_recipe_.types.push_back(Known(name) ? TypeOfVariable(name)
                                                   : rtde::FieldType::kDouble);
      }
      output_names_ = names;
    }
    return std::string(1, static_cast<char>(id)) + absl::StrJoin(types, ",");
  }

  // Handles one request; false ends the session.
  bool HandleRequest(rtde::RtdeClient& io, const rtde::Package& package, bool* started) {
    using rtde::PackageType;
    if (options_.ignore_requests) return true;
    if (options_.text_message_before_replies) {
      rtde::TextMessage m{"fake says hello", "fake_ur", 3};
      if (!io.SendPackage(PackageType::kTextMessage, rtde::EncodeTextMessage(m)).ok()) {
        return false;
      }
    }
    rtde::ByteReader r(package.payload);
    rtde::ByteWriter w;
    const auto type = static_cast<PackageType>(package.type);
    switch (type) {
      case PackageType::kRequestProtocolVersion: {
        uint16_t version = 0;
        r.U16(&version);
        requested_version_ = version;
        w.U8(!options_.refuse_protocol_version && version == 2 ? 1 : 0);
        break;
      }
      case PackageType::kGetUrControlVersion:
        w.U32(options_.version.major);
        w.U32(options_.version.minor);
        w.U32(options_.version.bugfix);
        w.U32(options_.version.build);
        break;
      case PackageType::kSetupOutputs: {
        double frequency = 0;
        r.Double(&frequency);
        {
          std::lock_guard<std::mutex> lock(mu_);
          output_frequency_hz_ = frequency;
        }
        w.Bytes(SetupReply(1, r.Rest(), true));
        break;
      }
      case PackageType::kSetupInputs:
        w.Bytes(SetupReply(2, r.Rest(), false));
        break;
      case PackageType::kStart:
        *started = true;
        w.U8(1);
        break;
      case PackageType::kPause:
        *started = false;
        w.U8(1);
        break;
      default:
        return true;  // data packages from the client: ignored
    }
    return io.SendPackage(type, w.data()).ok();
  }

  std::vector<rtde::FieldValue> Values(double t) {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<rtde::FieldValue> values;
    for (size_t i = 0; i < output_recipe_.names.size(); ++i) {
      const std::string& name = output_recipe_.names[i];
      if (name == "timestamp") {
        values.push_back(t);
      } else if (name == "actual_TCP_pose") {
        values.push_back(ToUrPose(pose_));
      } else if (name == "robot_mode") {
        values.push_back(options_.robot_mode);
      } else if (name == "safety_mode") {
        values.push_back(options_.safety_mode);
      } else if (name == "runtime_state") {
        values.push_back(uint32_t{2});  // PLAYING
      } else if (name == "actual_digital_output_bits") {
        values.push_back(uint64_t{digital_out0_ ? 1u : 0u});
      } else if (output_recipe_.types[i] == rtde::FieldType::kVector6d) {
        values.push_back(rtde::Vector6d{});
      } else {
        values.push_back(0.0);
      }
    }
    return values;
  }

  void Step(double dt) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!moving_) return;
    elapsed_s_ += dt;
    double s = std::min(1.0, elapsed_s_ / duration_s_);
    if (options_.never_reach) s = std::min(s, 0.5);
    const Quatd q = move_start_.quaternion().slerp(s, move_target_.quaternion());
    pose_ = SE3(q, move_start_.t() + s * (move_target_.t() - move_start_.t()));
    if (s >= 1.0) moving_ = false;
  }

  // Sends one streamed package (or the configured fault); false ends the session.
  bool StreamOne(rtde::RtdeClient& io, double t) {
    const int n = packages_sent_;
    if (n == options_.drop_after_packages) return false;
    if (n == options_.malformed_after_packages) {
      rtde::ByteWriter w;
      w.U16(options_.malformed_size);
      w.U8('U');
      (void)io.socket().WriteAll(w.data(), 1.0);
      WaitForStop();
      return false;
    }
    if (n == options_.stall_after_packages) {
      WaitForStop();
      return false;
    }
    rtde::Recipe recipe = output_recipe_copy();
    if (n == options_.unknown_recipe_after_packages) recipe.id = 9;
    absl::StatusOr<std::string> payload = rtde::EncodeDataPayload(recipe, Values(t));
    if (!payload.ok() || !io.SendPackage(rtde::PackageType::kDataPackage, *payload).ok()) {
      return false;
    }
    ++packages_sent_;
    return true;
  }

  rtde::Recipe output_recipe_copy() {
    std::lock_guard<std::mutex> lock(mu_);
    return output_recipe_;
  }

  void WaitForStop() {
    while (!stop_) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }

  void ServeRtde(TcpSocket socket) {
    rtde::RtdeClient io(std::move(socket));
    bool started = false;
    const Clock::time_point t0 = Clock::now();
    Clock::time_point next = t0;
    while (!stop_) {
      const double period = 1.0 / std::max(1.0, output_frequency_hz());
      const double wait =
          started ? std::max(0.0, std::chrono::duration<double>(next - Clock::now()).count())
                  : 0.02;
      absl::StatusOr<rtde::Package> package = io.ReadPackage(wait);
      if (package.ok()) {
        if (!HandleRequest(io, *package, &started)) return;
        continue;
      }
      if (!absl::IsDeadlineExceeded(package.status())) return;  // client gone
      if (!started) continue;
      Step(period);
      if (!StreamOne(io, std::chrono::duration<double>(Clock::now() - t0).count())) return;
      next += std::chrono::microseconds(static_cast<int64_t>(period * 1e6));
    }
  }

  // --- URScript -----------------------------------------------------------------------------

  void Execute(const std::string& program) {
    std::lock_guard<std::mutex> lock(mu_);
    scripts_.push_back(program);
    const size_t movel = program.find("movel(p[");
    if (movel != std::string::npos) {
      const char* c = program.c_str() + movel + 8;
      double p[6];
      for (double& v : p) {
        char* end = nullptr;
        v = std::strtod(c, &end);
        c = end + 1;  // ',' or ']'
      }
      const size_t vpos = program.find("v=", movel);
      const double speed = vpos == std::string::npos ? 0.25 : std::atof(program.c_str() + vpos + 2);
      absl::StatusOr<SE3> target = FromUrPose({p[0], p[1], p[2], p[3], p[4], p[5]});
      if (!target.ok()) return;
      move_start_ = pose_;
      move_target_ = *target;
      const double distance = (move_target_.t() - pose_.t()).norm();
      const double angle = RotationAngleBetween(pose_.R(), move_target_.R());
      duration_s_ = std::max({distance / speed, angle / options_.rotation_speed_rad_per_s, 1e-3});
      elapsed_s_ = 0;
      moving_ = true;
    }
    if (program.find("set_tool_digital_out(0, True)") != std::string::npos) digital_out0_ = true;
    if (program.find("set_tool_digital_out(0, False)") != std::string::npos) digital_out0_ = false;
  }

  void ServeScript(TcpSocket socket) {
    std::string buffer;
    Clock::time_point next_state = Clock::now();
    while (!stop_) {
      if (Clock::now() >= next_state) {  // the secondary interface's 10 Hz state stream
        if (!socket.WriteAll(std::string(64, '\x5a'), 0.5).ok()) return;
        next_state += std::chrono::milliseconds(100);
      }
      absl::StatusOr<bool> readable = socket.WaitReadable(0.01);
      if (!readable.ok()) return;
      if (!*readable) continue;
      char chunk[1024];
      const ssize_t n = ::recv(socket.fd(), chunk, sizeof(chunk), 0);
      if (n <= 0) return;
      buffer.append(chunk, static_cast<size_t>(n));
      size_t end;
      while ((end = buffer.find("\nend\n")) != std::string::npos) {
        Execute(buffer.substr(0, end + 5));
        buffer.erase(0, end + 5);
      }
    }
  }

  FakeUrOptions options_;  // guarded by mu_ where mutable at run time (safety_mode)
  mutable std::mutex mu_;
  SE3 pose_;
  bool moving_ = false;
  SE3 move_start_, move_target_;
  double duration_s_ = 1, elapsed_s_ = 0;
  bool digital_out0_ = false;
  std::vector<std::string> scripts_;
  std::vector<std::string> output_names_;
  double output_frequency_hz_ = 125;
  rtde::Recipe output_recipe_;
  std::atomic<int> packages_sent_{0};
  std::atomic<int> requested_version_{-1};
  std::atomic<bool> stop_{false};
  int rtde_listener_ = -1, script_listener_ = -1;
  uint16_t rtde_port_ = 0, script_port_ = 0;
  std::thread rtde_thread_, script_thread_;
};

}  // namespace ngf::bridges::testing

#endif  // NGF_TESTS_CLIENTS_BRIDGES_FAKE_UR_CONTROLLER_H_
