// ngf active-grasp: camera + robot + ngf-server, the closed loop (active_grasp.h).
#include <filesystem>
#include <iostream>

#include "absl/strings/str_format.h"
#include "ngf/active/episode.h"
#include "ngf/active_grasp/active_grasp.h"
#include "ngf/api/proto_convert.h"
#include "ngf/bridges/realsense_camera.h"
#include "ngf/bridges/replay_camera.h"
#include "ngf/bridges/sim_camera.h"
#include "ngf/bridges/sim_robot.h"
#include "ngf/bridges/ur_robot.h"
#include "ngf/cli/args.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/remote.h"
#include "ngf/cli/sim_setup.h"
#include "ngf/core/status.h"
#include "ngf/eval/detection_score.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/io/file.h"
#include "ngf/server/server.h"
#include "ngf/sim/perception_space.h"
#include "nlohmann/json.hpp"

namespace ngf::cli {
namespace {

constexpr const char* kUsage =
    "usage: ngf active-grasp [--server HOST:PORT] [--robot sim|ur] [--camera "
    "sim|replay|realsense]\n"
    "                        [--steps N] [--policy NAME] [--candidates N] [--stop-grasps N]\n"
    "                        [--no-execute] [--rig FILE.json] [--out DIR]\n"
    "                        [--scene ID] [--objects DIR]                 (sim camera)\n"
    "                        [--ur-host H] [--ur-rtde-port P] [--ur-script-port P]\n"
    "                        [--replay-root DIR --replay-scene N]         (replay camera)\n"
    "  The active grasp loop: observe, plan the next view on the server, move, ... until the\n"
    "  stop hint (10 grasps >= 0.5 by default) or N steps (default 10), then detect and execute\n"
    "  the best reachable grasp (pre-grasp 10 cm back, approach, close, lift). Without\n"
    "  --server an ngf-server runs in this process on loopback. The defaults are fully\n"
    "  simulated: simulated scene 100 seen by the simulated RealSense (640x360) on a SimRobot\n"
    "  whose base is 0.55 m from the table centre, starting at perception-space view 0. With a\n"
    "  sim camera the detected grasps are scored against the simulator's truth (AP).\n"
    "  --rig FILE.json: {\"T_W_B\": [16 values], \"T_E_C\": [16 values]} (row-major 4x4).\n";

FlagSpecs ActiveGraspFlags() {
  return MergeFlags({RemoteFlags(),
                     SceneFlags(),
                     {{"robot", StringFlag()},
                      {"camera", StringFlag()},
                      {"steps", IntFlag(0, 100)},
                      {"policy", StringFlag()},
                      {"candidates", IntFlag(1, 256)},
                      {"stop-grasps", IntFlag(0, 100000)},
                      {"no-execute", BoolFlag()},
                      {"rig", StringFlag()},
                      {"out", StringFlag()},
                      {"ur-host", StringFlag()},
                      {"ur-rtde-port", IntFlag(1, 65535)},
                      {"ur-script-port", IntFlag(1, 65535)},
                      {"replay-root", StringFlag()},
                      {"replay-scene", IntFlag(0, 9999)},
                      {"graspness", StringFlag()}}});
}

absl::StatusOr<SE3> PoseFromJson(const nlohmann::json& j, const std::string& key,
                                 const std::string& path) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 16) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", key, " needs 16 numbers"));
  }
  v1::Transform t;
  for (const auto& v : j[key]) {
    if (!v.is_number())
      return absl::InvalidArgumentError(absl::StrCat(path, ": ", key, ": not a number"));
    t.add_matrix(v.get<double>());
  }
  return api::FromProto(t, absl::StrCat(path, ": ", key));
}

absl::StatusOr<bridges::RigConfig> RigFromArgs(const Args& args) {
  if (!args.Has("rig")) return bridges::SimulatedRig();
  const std::string path = args.GetString("rig", "");
  NGF_ASSIGN_OR_RETURN(const std::string text, io::ReadFile(path, 1 << 20));
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": not a JSON object"));
  }
  bridges::RigConfig rig;
  NGF_ASSIGN_OR_RETURN(rig.T_W_B, PoseFromJson(j, "T_W_B", path));
  NGF_ASSIGN_OR_RETURN(rig.T_E_C, PoseFromJson(j, "T_E_C", path));
  return rig;
}

// Everything the loop drives, owned here.
struct Devices {
  std::unique_ptr<server::NgfServer> local_server;
  std::unique_ptr<client::NgfClient> client;
  std::unique_ptr<bridges::Camera> camera;
  std::unique_ptr<bridges::Robot> robot;
  SimSetup sim;  // the sim camera's world
};

absl::Status SetUpCamera(const Args& args, Devices* d) {
  const std::string kind = args.GetString("camera", "sim");
  if (kind == "sim") {
    NGF_ASSIGN_OR_RETURN(d->sim, SetUpScene(args));
    d->camera = std::make_unique<bridges::SimCamera>(
        d->sim.world, active::EpisodeSensorConfig(active::EpisodeConfig{}));
  } else if (kind == "replay") {
    if (!args.Has("replay-root"))
      return absl::InvalidArgumentError("--camera replay needs --replay-root DIR");
    NGF_ASSIGN_OR_RETURN(const int64_t scene, args.GetInt("replay-scene", 0));
    NGF_ASSIGN_OR_RETURN(d->camera, bridges::ReplayCamera::Open(args.GetString("replay-root", ""),
                                                                static_cast<int>(scene)));
  } else if (kind == "realsense") {
#if NGF_HAVE_REALSENSE
    NGF_ASSIGN_OR_RETURN(d->camera, bridges::RealSenseCamera::Open(bridges::RealSenseConfig{}));
#else
    return absl::FailedPreconditionError(
        "--camera realsense: this build has no librealsense2 (install it and reconfigure)");
#endif
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("--camera must be sim, replay or realsense, got '", kind, "'"));
  }
  return absl::OkStatus();
}

absl::Status SetUpRobot(const Args& args, const bridges::RigConfig& rig, Devices* d) {
  const std::string kind = args.GetString("robot", "sim");
  if (kind == "sim") {
    NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
    bridges::SimRobotConfig c;
    c.start_pose = bridges::TcpPoseForCamera(rig, space.pose(0));
    c.workspace_radius_m = 1.3;  // a UR-10's reach
    d->robot = std::make_unique<bridges::SimRobot>(c);
  } else if (kind == "ur") {
    bridges::UrRobotConfig c;
    c.host = args.GetString("ur-host", "");
    if (c.host.empty()) return absl::InvalidArgumentError("--robot ur needs --ur-host HOST");
    NGF_ASSIGN_OR_RETURN(const int64_t rtde, args.GetInt("ur-rtde-port", c.rtde_port));
    NGF_ASSIGN_OR_RETURN(const int64_t script, args.GetInt("ur-script-port", c.script_port));
    c.rtde_port = static_cast<uint16_t>(rtde);
    c.script_port = static_cast<uint16_t>(script);
    NGF_ASSIGN_OR_RETURN(d->robot, bridges::UrRobot::Connect(c));
  } else {
    return absl::InvalidArgumentError(absl::StrCat("--robot must be sim or ur, got '", kind, "'"));
  }
  return absl::OkStatus();
}

absl::Status SetUpServer(const Args& args, Devices* d) {
  if (!args.Has("server")) {
    server::ServerConfig c;
    c.address = "127.0.0.1:0";
    c.log_requests = false;
    NGF_ASSIGN_OR_RETURN(d->local_server, server::NgfServer::Start(c));
    std::vector<std::string> words = {"--server",
                                      absl::StrCat("127.0.0.1:", d->local_server->port())};
    NGF_ASSIGN_OR_RETURN(const Args local, Args::FromVector(words, RemoteFlags()));
    NGF_ASSIGN_OR_RETURN(d->client, ClientFromArgs(local));
  } else {
    NGF_ASSIGN_OR_RETURN(d->client, ClientFromArgs(args));
  }
  return absl::OkStatus();
}

absl::StatusOr<active_grasp::ActiveGraspConfig> LoopConfig(const Args& args,
                                                           const bridges::RigConfig& rig) {
  active_grasp::ActiveGraspConfig c;
  c.rig = rig;
  NGF_ASSIGN_OR_RETURN(const int64_t steps, args.GetInt("steps", c.max_steps));
  NGF_ASSIGN_OR_RETURN(const int64_t cands, args.GetInt("candidates", c.candidates));
  NGF_ASSIGN_OR_RETURN(const int64_t stop, args.GetInt("stop-grasps", c.stop_min_grasps));
  c.max_steps = static_cast<int>(steps);
  c.candidates = static_cast<int>(cands);
  c.stop_min_grasps = static_cast<int>(stop);
  NGF_ASSIGN_OR_RETURN(c.policy,
                       PolicyFromName(args.GetString("policy", "graspness_inconsistency")));
  c.execute = !args.GetBool("no-execute");
  const std::string g = args.GetString("graspness", "onnx");
  if (g != "onnx" && g != "geometric") {
    return absl::InvalidArgumentError(
        absl::StrCat("--graspness must be onnx or geometric, got '", g, "'"));
  }
  c.scene.mutable_options()->set_graspness(g == "onnx" ? v1::GRASPNESS_ONNX
                                                       : v1::GRASPNESS_GEOMETRIC);
  NGF_RETURN_IF_ERROR(c.Validate());
  return c;
}

void PrintReport(const active_grasp::ActiveGraspReport& r) {
  for (const auto& s : r.steps) {
    const Vec3d c = s.T_W_C.t();
    std::cout << absl::StrFormat(
        "  step %2d camera (%+.3f, %+.3f, %.3f) | observe %7.1f ms | plan %6.1f ms | gain %.4f | "
        "move %5.1f ms%s\n",
        s.step, c.x(), c.y(), c.z(), s.observe_ms, s.plan_ms, s.gain, s.move_ms,
        s.stop ? " | stop" : "");
  }
  std::cout << absl::StrFormat("  %s; %zu grasps (detect %.1f ms); %s", r.stop_reason,
                               r.grasps.size(), r.detect_ms, r.outcome);
  if (r.executed >= 0) {
    std::cout << absl::StrFormat(" grasp %d (score %.3f, %d skipped)", r.executed,
                                 r.grasps[r.executed].score(), r.skipped_grasps);
  }
  std::cout << absl::StrFormat("; total %.1f s\n", r.total_ms / 1e3);
}

// With a simulated camera: the detection's AP against the simulator's truth.
absl::Status ScoreAgainstTruth(const Devices& d, const active_grasp::ActiveGraspReport& r) {
  std::vector<grasp::Grasp> grasps;
  for (const v1::Grasp& g : r.grasps) {
    NGF_ASSIGN_OR_RETURN(grasp::Grasp x, api::FromProto(g, "grasp"));
    grasps.push_back(x);
  }
  NGF_ASSIGN_OR_RETURN(const eval::EvalScene truth, eval::EvalScene::FromSimWorld(*d.sim.world));
  NGF_ASSIGN_OR_RETURN(const eval::DetectionScore score,
                       eval::ScoreDetection(truth, grasp::GraspGroup(grasps)));
  std::cout << "  against the simulator's truth: " << eval::FormatDetectionScore(score) << "\n";
  return absl::OkStatus();
}

absl::Status Run(const Args& args) {
  NGF_ASSIGN_OR_RETURN(const bridges::RigConfig rig, RigFromArgs(args));
  NGF_ASSIGN_OR_RETURN(const active_grasp::ActiveGraspConfig config, LoopConfig(args, rig));
  Devices d;
  NGF_RETURN_IF_ERROR(SetUpServer(args, &d));
  NGF_RETURN_IF_ERROR(SetUpCamera(args, &d));
  NGF_RETURN_IF_ERROR(SetUpRobot(args, rig, &d));
  std::cout << "active-grasp: camera " << d.camera->kind() << ", robot " << d.robot->kind()
            << ", server " << d.client->options().address << (d.local_server ? " (in-process)" : "")
            << "\n";
  NGF_ASSIGN_OR_RETURN(const active_grasp::ActiveGraspReport report,
                       active_grasp::RunActiveGrasp(*d.client, *d.camera, *d.robot, config));
  PrintReport(report);
  if (d.sim.world) NGF_RETURN_IF_ERROR(ScoreAgainstTruth(d, report));
  if (args.Has("out")) {
    const std::string dir = args.GetString("out", "");
    NGF_RETURN_IF_ERROR(io::EnsureDirectory(dir));
    NGF_RETURN_IF_ERROR(
        io::WriteFileAtomic(dir + "/report.json", active_grasp::ReportJson(report)));
    std::cout << "  wrote " << dir << "/report.json\n";
  }
  return absl::OkStatus();
}

}  // namespace

int RunActiveGraspCommand(int argc, char** argv) {
  auto args = Args::Parse(argc, argv, 2, ActiveGraspFlags());
  if (!args.ok()) return FailCommand("active-grasp", args.status());
  if (args->GetBool("help")) {
    std::cout << kUsage;
    return 0;
  }
  const absl::Status st = Run(*args);
  if (!st.ok()) return FailCommand("active-grasp", st);
  return 0;
}

}  // namespace ngf::cli
