#include "ngf/active_grasp/active_grasp.h"

#include <algorithm>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "ngf/api/proto_convert.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "nlohmann/json.hpp"

namespace ngf::active_grasp {
namespace {

// A robot refusal that means "pick another target", not "stop".
bool Unreachable(const absl::Status& s) {
  return s.code() == absl::StatusCode::kOutOfRange ||
         s.code() == absl::StatusCode::kInvalidArgument;
}

absl::StatusOr<SE3> GraspPose(const v1::Grasp& g) {
  NGF_ASSIGN_OR_RETURN(const grasp::Grasp grasp, api::FromProto(g, "detect reply grasp"));
  return grasp.pose();
}

// Captures, observes and records one step.
absl::Status ObserveStep(client::NgfClient& server, bridges::Camera& camera, bridges::Robot& robot,
                         const ActiveGraspConfig& c, int step, ActiveGraspStep* out) {
  NGF_ASSIGN_OR_RETURN(const SE3 T_B_E, robot.TcpPose());
  bridges::CapturedFrame captured;
  NGF_ASSIGN_OR_RETURN(captured, camera.Capture(bridges::CameraPose(c.rig, T_B_E)));
  RgbdFrame& frame = captured.frame;
  if (!captured.has_pose) frame.T_W_C = bridges::CameraPose(c.rig, T_B_E);
  if (step == 0) {
    if (c.delete_existing) (void)server.DeleteScene(c.scene_id);
    v1::CreateSceneRequest create = c.scene;
    create.set_scene_id(c.scene_id);
    api::ToProto(frame.intrinsics, create.mutable_intrinsics());
    NGF_RETURN_IF_ERROR(server.CreateScene(create).status());
  }
  Timer t;
  NGF_RETURN_IF_ERROR(server.ObserveFrame(c.scene_id, frame).status());
  out->step = step;
  out->T_W_C = frame.T_W_C;
  out->observe_ms = t.ElapsedMs();
  return absl::OkStatus();
}

// Plans the next view and moves there; false in *stop when the hint says to stop.
absl::Status PlanAndMove(client::NgfClient& server, bridges::Robot& robot,
                         const ActiveGraspConfig& c, ActiveGraspStep* step, bool* stop,
                         std::string* reason) {
  v1::PlanNextRequest plan;
  plan.set_scene_id(c.scene_id);
  plan.set_policy(c.policy);
  v1::CapGenerator* cap = plan.mutable_cap();
  api::ToProto(step->T_W_C, cap->mutable_current_t_w_c());
  cap->set_center_x(c.center_W.x());
  cap->set_center_y(c.center_W.y());
  cap->set_center_z(c.center_W.z());
  cap->set_step_m(c.step_m);
  cap->set_count(static_cast<uint32_t>(c.candidates));
  cap->set_min_elevation_rad(c.min_elevation_rad);
  plan.mutable_options()->set_stop_min_grasps(static_cast<uint32_t>(c.stop_min_grasps));
  plan.mutable_options()->set_stop_min_grasp_score(c.stop_min_grasp_score);
  Timer t;
  NGF_ASSIGN_OR_RETURN(const v1::PlanNextReply reply, server.PlanNext(plan));
  step->plan_ms = t.ElapsedMs();
  step->stop = reply.stop();
  step->good_grasps = reply.good_grasps();
  if (reply.stop()) {
    *stop = true;
    *reason = absl::StrCat("stop hint: ", reply.stop_reason());
    return absl::OkStatus();
  }
  std::vector<int> order(reply.candidates_size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const auto& ca = reply.candidates(a);
    const auto& cb = reply.candidates(b);
    if (ca.has_gain() != cb.has_gain()) return ca.has_gain();
    return ca.gain() > cb.gain();
  });
  Timer move;
  for (int i : order) {
    if (!reply.candidates(i).has_gain()) break;
    NGF_ASSIGN_OR_RETURN(const SE3 T_W_C,
                         api::FromProto(reply.candidates(i).t_w_c(), "plan_next reply"));
    const absl::Status moved = robot.MoveLinear(bridges::TcpPoseForCamera(c.rig, T_W_C), c.move);
    if (moved.ok()) {
      step->gain = reply.candidates(i).gain();
      step->move_ms = move.ElapsedMs();
      return absl::OkStatus();
    }
    if (!Unreachable(moved)) return moved;
    ++step->skipped_candidates;
  }
  *stop = true;
  *reason = "no reachable candidate view";
  return absl::OkStatus();
}

// Tries the grasps best first; fills executed / skipped_grasps / outcome.
absl::Status Execute(bridges::Robot& robot, const ActiveGraspConfig& c, ActiveGraspReport* r) {
  const int n = std::min<int>(r->grasps.size(), c.max_grasp_attempts);
  for (int i = 0; i < n; ++i) {
    NGF_ASSIGN_OR_RETURN(const SE3 T_W_G, GraspPose(r->grasps[i]));
    if (T_W_G.R()(2, 0) > 0.2) {  // approaching from below the table plane
      ++r->skipped_grasps;
      continue;
    }
    const bridges::GraspMotion m = bridges::PlanGraspMotion(c.rig, T_W_G, c.standoff_m, c.lift_m);
    NGF_RETURN_IF_ERROR(robot.SetGripper(false));
    absl::Status s = robot.MoveLinear(m.pre_grasp_B, c.move);
    if (s.ok()) s = robot.MoveLinear(m.grasp_B, c.move);
    if (!s.ok()) {
      if (!Unreachable(s)) return s;
      ++r->skipped_grasps;
      continue;
    }
    NGF_RETURN_IF_ERROR(robot.SetGripper(true));
    NGF_RETURN_IF_ERROR(robot.MoveLinear(m.lift_B, c.move));
    r->executed = i;
    r->outcome = "executed";
    return absl::OkStatus();
  }
  r->outcome = r->grasps.empty() ? "no grasp" : "no reachable grasp";
  return absl::OkStatus();
}

}  // namespace

absl::Status ActiveGraspConfig::Validate() const {
  if (auto s = api::ValidateSceneId(scene_id, "scene_id"); !s.ok()) return s;
  const auto bad = [](const char* f, const auto& v) {
    return absl::InvalidArgumentError(absl::StrCat(f, ": ", v, " is out of range"));
  };
  if (max_steps < 0 || max_steps > 1000) return bad("max_steps", max_steps);
  if (candidates < 1 || candidates > 4096) return bad("candidates", candidates);
  if (!(step_m > 0) || step_m > 1) return bad("step_m", step_m);
  if (stop_min_grasps < 0) return bad("stop_min_grasps", stop_min_grasps);
  if (max_grasp_attempts < 1 || max_grasp_attempts > 1000) {
    return bad("max_grasp_attempts", max_grasp_attempts);
  }
  if (!(standoff_m >= 0) || standoff_m > 0.5) return bad("standoff_m", standoff_m);
  if (!(lift_m >= 0) || lift_m > 0.5) return bad("lift_m", lift_m);
  return rig.Validate();
}

absl::StatusOr<ActiveGraspReport> RunActiveGrasp(client::NgfClient& server, bridges::Camera& camera,
                                                 bridges::Robot& robot,
                                                 const ActiveGraspConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  Timer total;
  ActiveGraspReport r;
  r.stop_reason = "step limit";
  for (int step = 0; step <= config.max_steps; ++step) {
    ActiveGraspStep s;
    NGF_RETURN_IF_ERROR(ObserveStep(server, camera, robot, config, step, &s));
    bool stop = false;
    if (step < config.max_steps) {
      NGF_RETURN_IF_ERROR(PlanAndMove(server, robot, config, &s, &stop, &r.stop_reason));
    }
    r.steps.push_back(s);
    if (stop) break;
  }
  v1::DetectRequest detect;
  detect.set_scene_id(config.scene_id);
  Timer t;
  NGF_ASSIGN_OR_RETURN(const v1::DetectReply grasps, server.Detect(detect));
  r.detect_ms = t.ElapsedMs();
  r.grasps.assign(grasps.grasps().begin(), grasps.grasps().end());
  r.outcome = "not executed";
  if (config.execute) {
    Timer e;
    NGF_RETURN_IF_ERROR(Execute(robot, config, &r));
    r.execute_ms = e.ElapsedMs();
  }
  r.total_ms = total.ElapsedMs();
  return r;
}

std::string ReportJson(const ActiveGraspReport& r) {
  nlohmann::json j;
  j["stop_reason"] = r.stop_reason;
  j["outcome"] = r.outcome;
  j["executed"] = r.executed;
  j["skipped_grasps"] = r.skipped_grasps;
  j["grasps"] = r.grasps.size();
  j["detect_ms"] = r.detect_ms;
  j["execute_ms"] = r.execute_ms;
  j["total_ms"] = r.total_ms;
  if (r.executed >= 0) {
    const v1::Grasp& g = r.grasps[r.executed];
    j["executed_grasp"] = {
        {"score", g.score()},
        {"width", g.width()},
        {"depth", g.depth()},
        {"rotation", std::vector<float>(g.rotation().begin(), g.rotation().end())},
        {"translation", std::vector<float>(g.translation().begin(), g.translation().end())}};
  }
  nlohmann::json steps = nlohmann::json::array();
  for (const ActiveGraspStep& s : r.steps) {
    const Vec3d c = s.T_W_C.t();
    steps.push_back({{"step", s.step},
                     {"camera_W", {c.x(), c.y(), c.z()}},
                     {"observe_ms", s.observe_ms},
                     {"plan_ms", s.plan_ms},
                     {"move_ms", s.move_ms},
                     {"gain", s.gain},
                     {"stop", s.stop},
                     {"good_grasps", s.good_grasps},
                     {"skipped_candidates", s.skipped_candidates}});
  }
  j["steps"] = steps;
  return j.dump(2) + "\n";
}

}  // namespace ngf::active_grasp
