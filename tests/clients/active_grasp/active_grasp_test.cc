// The active-grasp loop end to end: a real server on loopback, a simulated camera, and a
// SimRobot or a UrRobot driving a fake UR controller over RTDE and URScript.
#include "ngf/active_grasp/active_grasp.h"

#include <gtest/gtest.h>

#include "clients/bridges/fake_ur_controller.h"
#include "ngf/active/episode.h"
#include "ngf/bridges/sim_camera.h"
#include "ngf/bridges/sim_robot.h"
#include "ngf/bridges/ur_robot.h"
#include "ngf/server/server.h"
#include "ngf/sim/perception_space.h"
#include "testing/test_paths.h"

namespace ngf::active_grasp {
namespace {

std::shared_ptr<const sim::SimWorld> World() {
  static std::shared_ptr<const sim::SimWorld> world = [] {
    auto lib = sim::ObjectLibrary::Load(::ngf::testing::ObjectsDir());
    EXPECT_TRUE(lib.ok()) << lib.status();
    auto scene = sim::GenerateScene(**lib, 100, 0);
    EXPECT_TRUE(scene.ok()) << scene.status();
    auto w = sim::SimWorld::Create(*lib, *scene);
    EXPECT_TRUE(w.ok()) << w.status();
    return *w;
  }();
  return world;
}

bridges::RigConfig Rig() { return bridges::SimulatedRig(); }

ActiveGraspConfig FastConfig(int steps) {
  ActiveGraspConfig c;
  c.rig = Rig();
  c.max_steps = steps;
  c.candidates = 6;
  c.stop_min_grasps = 0;  // run every step
  v1::SceneOptions* o = c.scene.mutable_options();
  o->set_iterations_first(40);
  o->set_iterations(10);
  o->set_rays(500);
  o->set_graspness(v1::GRASPNESS_GEOMETRIC);
  return c;
}

class ActiveGraspTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server::ServerConfig c;
    c.address = "127.0.0.1:0";
    c.log_requests = false;
    auto s = server::NgfServer::Start(c);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = *std::move(s);
    client::ClientOptions o;
    o.address = absl::StrCat("127.0.0.1:", server_->port());
    auto cl = client::NgfClient::Connect(o);
    ASSERT_TRUE(cl.ok());
    client_ = *std::move(cl);
    auto space = sim::PerceptionSpace::Create();
    ASSERT_TRUE(space.ok());
    start_T_B_E_ = bridges::TcpPoseForCamera(Rig(), space->pose(0));
  }
  bridges::SimCamera Camera() const {
    return bridges::SimCamera(World(), active::EpisodeSensorConfig(active::EpisodeConfig{}));
  }
  std::unique_ptr<server::NgfServer> server_;
  std::unique_ptr<client::NgfClient> client_;
  SE3 start_T_B_E_;
};

TEST_F(ActiveGraspTest, SimulatedLoopObservesMovesDetectsAndExecutes) {
  bridges::SimCamera camera = Camera();
  bridges::SimRobot robot({.start_pose = start_T_B_E_, .workspace_radius_m = 1.3});
  const ActiveGraspConfig config = FastConfig(3);
  auto report = RunActiveGrasp(*client_, camera, robot, config);
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_EQ(report->steps.size(), 4u);  // the start view + 3 next views
  EXPECT_EQ(report->stop_reason, "step limit");
  // Every next view is a step of ~10 cm from the last, where the robot put the camera.
  for (size_t i = 1; i < report->steps.size(); ++i) {
    const double d = (report->steps[i].T_W_C.t() - report->steps[i - 1].T_W_C.t()).norm();
    EXPECT_NEAR(d, config.step_m, 0.01) << "step " << i;
    EXPECT_GT(report->steps[i - 1].gain, 0);
  }
  auto info = client_->GetScene(config.scene_id);
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->num_views(), 4u);
  ASSERT_FALSE(report->grasps.empty());
  ASSERT_EQ(report->outcome, "executed");
  // The execution: open, pre-grasp 10 cm back along the approach, grasp, close, lift 10 cm.
  const auto& h = robot.history();
  ASSERT_GE(h.size(), 6u);
  const auto& lift = h[h.size() - 1];
  const auto& close = h[h.size() - 2];
  const auto& at = h[h.size() - 3];
  const auto& pre = h[h.size() - 4];
  const auto& open = h[h.size() - 5];
  EXPECT_EQ(open.kind, bridges::SimRobotEvent::Kind::kGripper);
  EXPECT_FALSE(open.gripper_closed);
  EXPECT_EQ(close.kind, bridges::SimRobotEvent::Kind::kGripper);
  EXPECT_TRUE(close.gripper_closed);
  const SE3 T_W_pre = Rig().T_W_B * pre.target;
  const SE3 T_W_at = Rig().T_W_B * at.target;
  const SE3 T_W_lift = Rig().T_W_B * lift.target;
  const v1::Grasp& g = report->grasps[report->executed];
  const Vec3d t(g.translation(0), g.translation(1), g.translation(2));
  const Vec3d approach(g.rotation(0), g.rotation(3), g.rotation(6));
  EXPECT_LT((T_W_at.t() - t).norm(), 1e-5);
  EXPECT_LT((T_W_pre.t() - (t - 0.10 * approach)).norm(), 1e-5);
  EXPECT_LT((T_W_lift.t() - (t + Vec3d(0, 0, 0.10))).norm(), 1e-5);
  // The TCP's z axis is the approach.
  EXPECT_LT((T_W_at.R().col(2) - approach).norm(), 1e-4);
}

TEST_F(ActiveGraspTest, StopHintEndsTheLoopEarly) {
  bridges::SimCamera camera = Camera();
  bridges::SimRobot robot({.start_pose = start_T_B_E_, .workspace_radius_m = 1.3});
  ActiveGraspConfig config = FastConfig(5);
  config.stop_min_grasps = 1;
  config.stop_min_grasp_score = 0.01;
  config.execute = false;
  auto report = RunActiveGrasp(*client_, camera, robot, config);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->steps.size(), 1u);
  EXPECT_TRUE(report->steps[0].stop);
  EXPECT_NE(report->stop_reason.find("stop hint"), std::string::npos) << report->stop_reason;
  EXPECT_EQ(report->outcome, "not executed");
  EXPECT_TRUE(robot.history().empty());
}

TEST_F(ActiveGraspTest, UnreachableViewsAndGraspsAreSkipped) {
  bridges::SimCamera camera = Camera();
  // A robot that reaches nothing but where it already is: every next view and every grasp is
  // out of reach.
  bridges::SimRobot robot({.start_pose = start_T_B_E_, .workspace_radius_m = 0.05});
  auto report = RunActiveGrasp(*client_, camera, robot, FastConfig(2));
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->stop_reason, "no reachable candidate view");
  EXPECT_EQ(report->steps.size(), 1u);
  EXPECT_GT(report->steps[0].skipped_candidates, 0);
  EXPECT_EQ(report->outcome, report->grasps.empty() ? "no grasp" : "no reachable grasp");
}

TEST_F(ActiveGraspTest, LoopDrivesAUrControllerOverRtde) {
  bridges::testing::FakeUrOptions fake_options;
  fake_options.start_pose = start_T_B_E_;
  bridges::testing::FakeUrController fake(fake_options);
  bridges::UrRobotConfig ur;
  ur.host = "127.0.0.1";
  ur.rtde_port = fake.rtde_port();
  ur.script_port = fake.script_port();
  ur.gripper_wait_s = 0.01;
  auto robot = bridges::UrRobot::Connect(ur);
  ASSERT_TRUE(robot.ok()) << robot.status();
  bridges::SimCamera camera = Camera();
  ActiveGraspConfig config = FastConfig(1);
  config.move.speed_m_per_s = 1.0;
  config.move.acceleration_m_per_s2 = 3.0;
  auto report = RunActiveGrasp(*client_, camera, **robot, config);
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_EQ(report->steps.size(), 2u);
  // The second view was taken where the controller reported the TCP.
  auto pose = (*robot)->TcpPose();
  ASSERT_TRUE(pose.ok());
  EXPECT_NEAR((report->steps[1].T_W_C.t() - report->steps[0].T_W_C.t()).norm(), config.step_m,
              0.01);
  if (report->outcome == "executed") {
    const auto scripts = fake.scripts();
    ASSERT_GE(scripts.size(), 5u);  // view move, open, pre-grasp, grasp, close, lift
    EXPECT_NE(scripts.back().find("movel(p["), std::string::npos);
  }
}

}  // namespace
}  // namespace ngf::active_grasp
