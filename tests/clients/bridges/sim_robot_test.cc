// SimRobot and the shared request validation of robot.h.
#include "ngf/bridges/sim_robot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

namespace ngf::bridges {
namespace {

using ::testing::HasSubstr;

TEST(ValidateMoveRequest, AcceptsRigidTargetsAndNamesBadFields) {
  EXPECT_TRUE(ValidateMoveRequest(SE3::RotZ(1.0), MoveOptions{}).ok());
  SE3 inf = SE3::Identity();
  inf.t()[2] = std::numeric_limits<double>::infinity();
  EXPECT_THAT(ValidateMoveRequest(inf, {}).message(), HasSubstr("T_B_E.t[2]"));
  SE3 nan_r = SE3::Identity();
  nan_r.R()(2, 0) = std::nan("");
  EXPECT_THAT(ValidateMoveRequest(nan_r, {}).message(), HasSubstr("T_B_E.R(2,0)"));
  SE3 mirror = SE3::Identity();
  mirror.R()(2, 2) = -1;
  absl::Status s = ValidateMoveRequest(mirror, {});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("determinant"));
  MoveOptions zero_timeout;
  zero_timeout.timeout_s = 0;
  EXPECT_THAT(ValidateMoveRequest(SE3(), zero_timeout).message(), HasSubstr("options.timeout_s"));
  MoveOptions nan_tolerance;
  nan_tolerance.position_tolerance_m = std::nan("");
  EXPECT_THAT(ValidateMoveRequest(SE3(), nan_tolerance).message(),
              HasSubstr("options.position_tolerance_m"));
}

TEST(RotationAngleBetween, SmallAndLargeAngles) {
  EXPECT_NEAR(RotationAngleBetween(Mat3d::Identity(), SE3::RotZ(1e-7).R()), 1e-7, 1e-15);
  EXPECT_NEAR(RotationAngleBetween(SE3::RotZ(0.2).R(), SE3::RotZ(0.5).R()), 0.3, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(Mat3d::Identity(), SE3::RotZ(M_PI).R()), M_PI, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(SE3::RotZ(3.0).R(), SE3::RotZ(-3.0).R()), 2 * M_PI - 6.0, 1e-12);
}

TEST(SimRobot, StartsAtTheConfiguredPose) {
  SimRobotConfig config;
  config.start_pose = SE3(SE3::RotZ(0.3).R(), Vec3d(0.1, 0.2, 0.3));
  config.start_gripper_closed = true;
  SimRobot robot(config);
  EXPECT_EQ(robot.kind(), "sim");
  absl::StatusOr<SE3> pose = robot.TcpPose();
  ASSERT_TRUE(pose.ok());
  EXPECT_EQ(pose->MaxAbsDiff(config.start_pose), 0);
  EXPECT_TRUE(robot.gripper_closed());
  EXPECT_TRUE(robot.history().empty());
}

TEST(SimRobot, RecordsMovesAndGripperEventsInOrder) {
  SimRobot sim;
  Robot& robot = sim;  // through the interface
  const SE3 a = SE3::Translation(Vec3d(0.4, 0.0, 0.3));
  const SE3 b(SE3::RotZ(0.5).R(), Vec3d(0.4, 0.2, 0.3));
  MoveOptions slow;
  slow.speed_m_per_s = 0.1;
  ASSERT_TRUE(robot.MoveLinear(a).ok());
  ASSERT_TRUE(robot.SetGripper(true).ok());
  ASSERT_TRUE(robot.MoveLinear(b, slow).ok());
  ASSERT_TRUE(robot.SetGripper(false).ok());
  EXPECT_EQ(robot.TcpPose()->MaxAbsDiff(b), 0);
  ASSERT_EQ(sim.history().size(), 4u);
  EXPECT_EQ(sim.history()[0].kind, SimRobotEvent::Kind::kMove);
  EXPECT_NEAR(sim.history()[0].path_length_m, 0.2, 1e-12);  // from (0.4, 0, 0.5)
  EXPECT_EQ(sim.history()[1].kind, SimRobotEvent::Kind::kGripper);
  EXPECT_TRUE(sim.history()[1].gripper_closed);
  EXPECT_EQ(sim.history()[1].target.MaxAbsDiff(a), 0);  // where it closed
  EXPECT_EQ(sim.history()[2].options.speed_m_per_s, 0.1);
  EXPECT_NEAR(sim.history()[2].duration_s, 2.0, 1e-12);
  EXPECT_FALSE(sim.history()[3].gripper_closed);
  EXPECT_FALSE(sim.gripper_closed());
  ASSERT_EQ(sim.targets().size(), 2u);
  EXPECT_EQ(sim.targets()[1].MaxAbsDiff(b), 0);
  EXPECT_NEAR(sim.motion_time_s(), 0.2 / 0.25 + 2.0, 1e-12);
}

TEST(SimRobot, WorkspaceLimitIsOutOfRangeAndChangesNothing) {
  SimRobotConfig config;
  config.workspace_radius_m = 1.0;
  SimRobot robot(config);
  absl::Status s = robot.MoveLinear(SE3::Translation(Vec3d(0.9, 0.6, 0.0)));
  EXPECT_EQ(s.code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(s.message(), HasSubstr("(0.9000, 0.6000, 0.0000)"));
  EXPECT_THAT(s.message(), HasSubstr("1.0817"));
  EXPECT_TRUE(robot.history().empty());
  EXPECT_EQ(robot.TcpPose()->MaxAbsDiff(config.start_pose), 0);
  EXPECT_TRUE(robot.MoveLinear(SE3::Translation(Vec3d(0.9, 0.4, 0.0))).ok());
}

TEST(SimRobot, InvalidRequestsAreRefused) {
  SimRobot robot;
  SE3 bad = SE3::Identity();
  bad.t()[0] = std::nan("");
  absl::Status s = robot.MoveLinear(bad);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("T_B_E.t[0]"));
  MoveOptions options;
  options.acceleration_m_per_s2 = 0;
  EXPECT_THAT(robot.MoveLinear(SE3(), options).message(),
              HasSubstr("options.acceleration_m_per_s2"));
  EXPECT_TRUE(robot.history().empty());
}

TEST(SimRobot, InjectedFailureAffectsOnlyTheNextCommand) {
  SimRobot robot;
  robot.FailNextCommand(absl::UnavailableError("cable pulled"));
  absl::Status s = robot.MoveLinear(SE3::Translation(Vec3d(0.3, 0, 0.3)));
  EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(robot.history().empty());
  EXPECT_TRUE(robot.MoveLinear(SE3::Translation(Vec3d(0.3, 0, 0.3))).ok());
  robot.FailNextCommand(absl::AbortedError("gripper jammed"));
  EXPECT_EQ(robot.SetGripper(true).code(), absl::StatusCode::kAborted);
  EXPECT_FALSE(robot.gripper_closed());
  EXPECT_EQ(robot.history().size(), 1u);
}

}  // namespace
}  // namespace ngf::bridges
