// UrRobot against the loopback fake controller, and the pose / URScript conversions.
#include "ngf/bridges/ur_robot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "fake_ur_controller.h"

namespace ngf::bridges {
namespace {

using ::ngf::bridges::testing::FakeUrController;
using ::ngf::bridges::testing::FakeUrOptions;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

Mat3d AxisAngle(const Vec3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

TEST(UrPose, RotationVectorOfKnownRotations) {
  EXPECT_NEAR((RotationVectorFromMatrix(AxisAngle(Vec3d::UnitZ(), 0.5)) - Vec3d(0, 0, 0.5)).norm(),
              0, 1e-12);
  EXPECT_EQ(RotationVectorFromMatrix(Mat3d::Identity()), Vec3d::Zero());
  const Mat3d flip_x = (Mat3d() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished();
  EXPECT_NEAR((RotationVectorFromMatrix(flip_x) - Vec3d(M_PI, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((RotationMatrixFromVector(Vec3d(M_PI, 0, 0)) - flip_x).cwiseAbs().maxCoeff(), 0,
              1e-12);
}

TEST(UrPose, RotationVectorRoundTripNearZeroAndPi) {
  const Vec3d axes[] = {Vec3d::UnitX(), Vec3d::UnitY(), Vec3d::UnitZ(), Vec3d(1, -2, 0.5),
                        Vec3d(-0.3, 0.1, 0.9)};
  const double angles[] = {0,      1e-12,       1e-8,        1e-5,         0.3, 2.0,
                           M_PI_2, M_PI - 1e-3, M_PI - 1e-7, M_PI - 1e-10, M_PI};
  for (const Vec3d& axis : axes) {
    for (double angle : angles) {
      const Mat3d R = AxisAngle(axis, angle);
      const Vec3d r = RotationVectorFromMatrix(R);
      EXPECT_LE(r.norm(), M_PI + 1e-12);
      EXPECT_NEAR(r.norm(), angle, 1e-9) << "axis " << axis.transpose() << " angle " << angle;
      const Mat3d back = RotationMatrixFromVector(r);
      EXPECT_NEAR((back - R).cwiseAbs().maxCoeff(), 0, 1e-12)
          << "axis " << axis.transpose() << " angle " << angle;
      // Away from π the vector is unique: axis × angle.
      if (angle > 1e-6 && angle < M_PI - 1e-6) {
        EXPECT_NEAR((r - axis.normalized() * angle).norm(), 0, 1e-9);
      }
    }
  }
}

TEST(UrPose, SE3RoundTripAndNonFinite) {
  std::srand(7);
  for (int i = 0; i < 200; ++i) {
    const Quatd q = Quatd::UnitRandom();
    const SE3 T(q, Vec3d::Random());
    absl::StatusOr<SE3> back = FromUrPose(ToUrPose(T));
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_LT(back->MaxAbsDiff(T), 1e-12);
  }
  absl::StatusOr<SE3> bad = FromUrPose({0, 0, 0, std::nan(""), 0, 0});
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("rx"));
}

TEST(UrScript, NumbersAndPrograms) {
  EXPECT_EQ(FormatUrNumber(0.25), "0.25");
  EXPECT_EQ(FormatUrNumber(-1), "-1");
  EXPECT_EQ(FormatUrNumber(0), "0");
  EXPECT_EQ(FormatUrNumber(-1e-9), "0");
  EXPECT_EQ(FormatUrNumber(M_PI), "3.141593");
  EXPECT_EQ(FormatUrNumber(1200), "1200");
  EXPECT_EQ(WrapUrScript("f", "a()\n\nb()\n"), "def f():\n  a()\n  b()\nend\n");
  MoveOptions options;
  options.speed_m_per_s = 0.5;
  EXPECT_EQ(MovelScript(SE3::Translation(Vec3d(0.4, -0.1, 0.3)), options),
            "def ngf_move():\n  movel(p[0.4,-0.1,0.3,0,0,0], a=1.2, v=0.5)\nend\n");
}

std::unique_ptr<UrRobot> ConnectRobot(const UrRobotConfig& config) {
  absl::StatusOr<std::unique_ptr<UrRobot>> robot = UrRobot::Connect(config);
  EXPECT_TRUE(robot.ok()) << robot.status();
  return robot.ok() ? std::move(*robot) : nullptr;
}
std::unique_ptr<UrRobot> ConnectRobot(const FakeUrController& fake) {
  return ConnectRobot(fake.RobotConfig());
}

TEST(UrRobot, ConnectStreamsThePose) {
  FakeUrController fake;
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  EXPECT_EQ(robot->kind(), "ur");
  EXPECT_EQ(robot->controller_version().major, 5u);
  EXPECT_EQ(fake.output_names(), UrOutputVariables());
  EXPECT_EQ(fake.output_frequency_hz(), 125);
  absl::StatusOr<SE3> pose = robot->TcpPose();
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_LT(pose->MaxAbsDiff(fake.tcp_pose()), 1e-12);
  absl::StatusOr<UrState> state = robot->State();
  ASSERT_TRUE(state.ok()) << state.status();
  EXPECT_EQ(state->robot_mode, kUrRobotModeRunning);
  EXPECT_EQ(state->safety_mode, kUrSafetyModeNormal);
  EXPECT_EQ(state->runtime_state, 2u);
  EXPECT_GE(state->packages, 1u);
}

TEST(UrRobot, PoseStreamUpdatesTcpPose) {
  FakeUrController fake;
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  const SE3 moved(AxisAngle(Vec3d(0, 1, 1), M_PI - 1e-9), Vec3d(0.2, 0.5, 0.1));
  fake.set_tcp_pose(moved);
  const Clock::time_point t0 = Clock::now();
  double diff = 1;
  while (SecondsSince(t0) < 2 && diff > 1e-9) {
    absl::StatusOr<SE3> pose = robot->TcpPose();
    ASSERT_TRUE(pose.ok()) << pose.status();
    diff = pose->MaxAbsDiff(moved);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_LT(diff, 1e-9);
}

TEST(UrRobot, MoveLinearReachesTheTargetWithTheExpectedScript) {
  FakeUrController fake;
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  const SE3 target(fake.tcp_pose().R(), Vec3d(0.45, -0.1, 0.3));
  MoveOptions options;
  options.speed_m_per_s = 0.5;
  options.timeout_s = 5;
  const Clock::time_point t0 = Clock::now();
  ASSERT_TRUE(robot->MoveLinear(target, options).ok());
  EXPECT_GE(SecondsSince(t0), 0.05);  // 5 cm at 0.5 m/s: the wait is real
  ASSERT_EQ(fake.scripts().size(), 1u);
  EXPECT_EQ(fake.scripts()[0],
            "def ngf_move():\n  movel(p[0.45,-0.1,0.3,3.141593,0,0], a=1.2, v=0.5)\nend\n");
  absl::StatusOr<SE3> pose = robot->TcpPose();
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_LE((pose->t() - target.t()).norm(), options.position_tolerance_m);
}

TEST(UrRobot, MoveLinearWithRotation) {
  FakeUrController fake;
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  const SE3 start = fake.tcp_pose();
  const SE3 target(start.R() * AxisAngle(Vec3d::UnitZ(), 0.3), start.t() + Vec3d(0, 0.03, -0.02));
  MoveOptions options;
  options.speed_m_per_s = 0.5;
  options.position_tolerance_m = 0.001;
  options.rotation_tolerance_rad = 0.005;
  options.timeout_s = 5;
  ASSERT_TRUE(robot->MoveLinear(target, options).ok());
  absl::StatusOr<SE3> pose = robot->TcpPose();
  ASSERT_TRUE(pose.ok());
  EXPECT_LE(RotationAngleBetween(pose->R(), target.R()), options.rotation_tolerance_rad);
  EXPECT_EQ(fake.scripts()[0], MovelScript(target, options));
}

TEST(UrRobot, NeverReachedIsDeadlineExceededWithTheDistance) {
  FakeUrOptions fake_options;
  fake_options.never_reach = true;
  FakeUrController fake(fake_options);
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  const SE3 target(fake.tcp_pose().R(), fake.tcp_pose().t() + Vec3d(0.1, 0, 0));
  MoveOptions options;
  options.speed_m_per_s = 1.0;
  options.timeout_s = 0.5;
  const Clock::time_point t0 = Clock::now();
  absl::Status s = robot->MoveLinear(target, options);
  EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_THAT(s.message(), HasSubstr("still 0.05"));  // stopped halfway
  EXPECT_THAT(s.message(), HasSubstr("rad away"));
  EXPECT_GE(SecondsSince(t0), 0.5);
  EXPECT_LT(SecondsSince(t0), 1.5);
}

TEST(UrRobot, DroppedConnectionIsUnavailableNotAHang) {
  FakeUrOptions fake_options;
  fake_options.drop_after_packages = 40;  // ≈ 0.3 s at 125 Hz
  FakeUrController fake(fake_options);
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  const SE3 target(fake.tcp_pose().R(), fake.tcp_pose().t() + Vec3d(0, 0.5, 0));
  MoveOptions options;
  options.speed_m_per_s = 0.1;  // 5 s of motion
  options.timeout_s = 20;
  const Clock::time_point t0 = Clock::now();
  absl::Status s = robot->MoveLinear(target, options);
  EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(s.message(), HasSubstr("RTDE connection lost"));
  EXPECT_LT(SecondsSince(t0), 3);
  EXPECT_EQ(robot->TcpPose().status().code(), absl::StatusCode::kUnavailable);
}

TEST(UrRobot, StalledStreamIsUnavailable) {
  FakeUrOptions fake_options;
  fake_options.stall_after_packages = 10;
  FakeUrController fake(fake_options);
  UrRobotConfig config = fake.RobotConfig();
  config.stale_timeout_s = 0.2;
  auto robot = ConnectRobot(config);
  ASSERT_NE(robot, nullptr);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  absl::StatusOr<SE3> pose = robot->TcpPose();
  EXPECT_EQ(pose.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(pose.status().message(), HasSubstr("s old"));
  EXPECT_EQ(robot->MoveLinear(fake.tcp_pose()).code(), absl::StatusCode::kUnavailable);
}

TEST(UrRobot, MalformedPackageEndsTheStream) {
  FakeUrOptions fake_options;
  fake_options.malformed_after_packages = 10;
  fake_options.malformed_size = 1;
  FakeUrController fake(fake_options);
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  absl::StatusOr<SE3> pose = robot->TcpPose();
  EXPECT_EQ(pose.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(pose.status().message(), HasSubstr("size 1"));
}

TEST(UrRobot, HandshakeFailuresAreClear) {
  FakeUrOptions refuse;
  refuse.refuse_protocol_version = true;
  FakeUrController refusing(refuse);
  absl::StatusOr<std::unique_ptr<UrRobot>> r1 = UrRobot::Connect(refusing.RobotConfig());
  EXPECT_EQ(r1.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(r1.status().message(), HasSubstr("protocol version 2"));

  FakeUrOptions missing;
  missing.not_found_variable = "runtime_state";
  FakeUrController lacking(missing);
  absl::StatusOr<std::unique_ptr<UrRobot>> r2 = UrRobot::Connect(lacking.RobotConfig());
  EXPECT_EQ(r2.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r2.status().message(), HasSubstr("runtime_state"));

  UrRobotConfig no_host;
  EXPECT_EQ(UrRobot::Connect(no_host).status().code(), absl::StatusCode::kInvalidArgument);

  UrRobotConfig closed = lacking.RobotConfig();
  closed.rtde_port = refusing.script_port();  // not an RTDE server: no reply
  closed.io_timeout_s = 0.2;
  EXPECT_FALSE(UrRobot::Connect(closed).ok());
}

TEST(UrRobot, InvalidTargetsAreRefusedBeforeSending) {
  FakeUrController fake;
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  const SE3 start = fake.tcp_pose();
  SE3 nan_target = start;
  nan_target.t()[1] = std::numeric_limits<double>::quiet_NaN();
  absl::Status s = robot->MoveLinear(nan_target);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("T_B_E.t[1]"));

  SE3 sheared = start;
  sheared.R()(0, 1) = 0.2;
  s = robot->MoveLinear(sheared);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("orthonormal"));

  MoveOptions negative;
  negative.speed_m_per_s = -1;
  s = robot->MoveLinear(start, negative);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("options.speed_m_per_s"));

  MoveOptions fast;
  fast.speed_m_per_s = 3;
  s = robot->MoveLinear(start, fast);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("max_speed_m_per_s"));

  s = robot->MoveLinear(SE3(start.R(), Vec3d(1.5, 0, 0.5)));
  EXPECT_EQ(s.code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(s.message(), HasSubstr("(1.5000, 0.0000, 0.5000)"));

  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_TRUE(fake.scripts().empty());
}

TEST(UrRobot, SafetyStopRefusesAndAbortsMotion) {
  FakeUrOptions fake_options;
  fake_options.safety_mode = 3;  // PROTECTIVE_STOP
  FakeUrController fake(fake_options);
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  absl::Status s = robot->MoveLinear(fake.tcp_pose());
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("PROTECTIVE_STOP"));

  fake.set_safety_mode(1);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  MoveOptions slow;
  slow.speed_m_per_s = 0.05;
  slow.timeout_s = 10;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    fake.set_safety_mode(3);
  });
  s = robot->MoveLinear(SE3(fake.tcp_pose().R(), fake.tcp_pose().t() + Vec3d(0, 0, 0.2)), slow);
  stopper.join();
  EXPECT_EQ(s.code(), absl::StatusCode::kAborted);
  EXPECT_THAT(s.message(), HasSubstr("safety_mode 3"));
}

TEST(UrRobot, GripperSendsTheConfiguredSnippet) {
  FakeUrController fake;
  UrRobotConfig config = fake.RobotConfig();
  auto robot = ConnectRobot(config);
  ASSERT_NE(robot, nullptr);
  ASSERT_TRUE(robot->SetGripper(true).ok());
  ASSERT_TRUE(fake.WaitForScripts(1, 1.0));
  EXPECT_EQ(fake.scripts()[0],
            "def ngf_gripper():\n  set_tool_digital_out(0, True)\n  sleep(0.5)\nend\n");
  EXPECT_TRUE(fake.digital_out0());
  ASSERT_TRUE(robot->SetGripper(false).ok());
  ASSERT_TRUE(fake.WaitForScripts(2, 1.0));
  EXPECT_EQ(fake.scripts()[1],
            "def ngf_gripper():\n  set_tool_digital_out(0, False)\n  sleep(0.5)\nend\n");
  EXPECT_FALSE(fake.digital_out0());
}

TEST(UrRobot, CustomGripperSnippetAndWait) {
  FakeUrController fake;
  UrRobotConfig config = fake.RobotConfig();
  config.gripper_close_script = "rq_close()";
  config.gripper_wait_s = 0.2;
  auto robot = ConnectRobot(config);
  ASSERT_NE(robot, nullptr);
  const Clock::time_point t0 = Clock::now();
  ASSERT_TRUE(robot->SetGripper(true).ok());
  EXPECT_GE(SecondsSince(t0), 0.2);
  ASSERT_TRUE(fake.WaitForScripts(1, 1.0));
  EXPECT_EQ(fake.scripts()[0], "def ngf_gripper():\n  rq_close()\nend\n");
}

TEST(UrRobot, SurvivesTheSecondaryStateStream) {
  // The script port streams 64 bytes every 100 ms; the reader drains them, so a later move
  // still goes through after a while.
  FakeUrController fake;
  auto robot = ConnectRobot(fake);
  ASSERT_NE(robot, nullptr);
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  MoveOptions options;
  options.speed_m_per_s = 1.0;
  options.timeout_s = 5;
  EXPECT_TRUE(
      robot->MoveLinear(SE3(fake.tcp_pose().R(), fake.tcp_pose().t() + Vec3d(0, 0, 0.02)), options)
          .ok());
}

}  // namespace
}  // namespace ngf::bridges
