// ngf demo: the README's first command, the whole active loop on one simulated test-seen scene
// (active/episode.h): the start view, then 10 next-best-view steps with the graspness-
// inconsistency policy on the 9–11 cm ring, each observed by the RealSense model and mapped into
// the Neural Graspness Field, with grasps detected and scored against the simulator's truth after
// every step. Prints the chosen view, its gain, the AP and the timings per step; writes the final
// mesh, the grasps, the trajectory figure, the episode CSV and the sensor frames.
#include <iostream>

#include "absl/strings/str_format.h"
#include "ngf/active/episode.h"
#include "ngf/active/episode_io.h"
#include "ngf/active/trajectory_svg.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/map_setup.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"
#include "ngf/io/ply.h"

namespace ngf::cli {
namespace {

void PrintStep(const active::EpisodeStep& s) {
  const std::string chosen = s.step == 0  ? absl::StrFormat("start view %3d", s.view)
                             : s.view < 0 ? std::string("no candidate left")
                                          : absl::StrFormat("view %3d (gain %.4f of %d candidates)",
                                                            s.view, s.gain, s.candidates);
  std::cout << absl::StrFormat(
      "  step %2d: %-40s AP %5.2f (AP0.8 %5.2f, AP0.4 %5.2f), %3d grasps ≥ 0.5%s | plan %4.0f "
      "ms, map %4.0f ms, detect %4.0f ms\n",
      s.step, chosen, 100 * s.score.graspnet.ap, 100 * s.score.graspnet.ap_08,
      100 * s.score.graspnet.ap_04, s.good_grasps, s.stop_hint ? " (stop hint)" : "", s.plan_ms,
      s.observe_ms, s.detect_ms);
  std::cout.flush();
}

// The frames the scene observed, as the sensor delivered them.
absl::Status WriteSensorFrames(const std::string& out, const active::EpisodeWorld& world,
                               const active::EpisodeConfig& config,
                               const active::EpisodeResult& episode) {
  const sim::RgbdSensor sensor(active::EpisodeSensorConfig(config));
  for (const active::EpisodeStep& s : episode.steps) {
    if (s.view < 0) continue;
    NGF_ASSIGN_OR_RETURN(
        const RgbdFrame frame,
        sensor.Render(*world.world, world.space->pose(s.view), static_cast<uint64_t>(s.view)));
    const std::string stem = absl::StrFormat("%s/step_%02d_view_%03d", out, s.step, s.view);
    NGF_RETURN_IF_ERROR(io::WriteDepthPng(stem + "_depth.png", frame.depth_m));
    NGF_RETURN_IF_ERROR(io::WriteColorPng(stem + "_rgb.png", frame.rgb));
  }
  return absl::OkStatus();
}

absl::Status RunDemo(const Args& args) {
  Timer total;
  const std::string out = args.GetString("out", "ngf_demo_out");
  NGF_RETURN_IF_ERROR(Annotate(io::EnsureDirectory(out), "--out"));
  NGF_ASSIGN_OR_RETURN(const int64_t scene_id, args.GetInt("scene", 100));
  NGF_ASSIGN_OR_RETURN(const int64_t steps, args.GetInt("steps", 10));
  NGF_ASSIGN_OR_RETURN(const int64_t seed, args.GetInt("sensor-seed", 0));
  NGF_ASSIGN_OR_RETURN(
      const active::EpisodePolicy policy,
      active::ParseEpisodePolicy(args.GetString("policy", "graspness_inconsistency")));
  NGF_ASSIGN_OR_RETURN(const auto model, GraspnessModelFromArgs(args));
  active::EpisodeConfig config;
  config.steps = static_cast<int>(steps);
  config.seed = static_cast<uint64_t>(seed);
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(ResolveObjectsDir(args)));
  std::cout << absl::StrFormat("ngf demo: scene %d, policy %s, %d steps, %dx%d RealSense frames\n",
                               scene_id, policy.name(), config.steps,
                               config.sensor.intrinsics.width, config.sensor.intrinsics.height);
  NGF_ASSIGN_OR_RETURN(
      const active::EpisodeWorld world,
      active::EpisodeWorld::Create(library, static_cast<int>(scene_id), model, config.contacts));
  for (const sim::SceneObject& o : world.world->scene().objects) {
    auto info = library->Info(o.object_id);
    std::cout << absl::StrFormat("  object %2d %-22s at [%+.3f %+.3f %+.3f] m\n", o.object_id,
                                 info.ok() ? (*info)->name : "?", o.T_W_O.t().x(), o.T_W_O.t().y(),
                                 o.T_W_O.t().z());
  }
  std::unique_ptr<scene::Scene> scene;
  NGF_ASSIGN_OR_RETURN(const active::EpisodeResult episode,
                       active::RunEpisode(world, policy, config, PrintStep, &scene));
  // Outputs: the final field's mesh and grasps, the trajectory, the episode, the frames.
  NGF_RETURN_IF_ERROR(scene->ExportMeshPly(out + "/mesh_graspness.ply"));
  NGF_RETURN_IF_ERROR(
      scene->ExportMeshPly(out + "/mesh_rgb.ply", scene::MeshColoring::kAppearance));
  NGF_RETURN_IF_ERROR(io::WritePly(out + "/scene.ply", world.world->SceneMesh(true)));
  NGF_ASSIGN_OR_RETURN(const grasp::GraspGroup grasps, scene->Detect(config.detection));
  NGF_RETURN_IF_ERROR(grasp::WriteGraspNpy(out + "/grasps.npy", grasps));
  NGF_RETURN_IF_ERROR(WriteGraspsPly(out + "/grasps.ply", *scene, grasps, 50));
  active::Trajectory path{.label = policy.name(), .centers_W = {}};
  for (const active::EpisodeStep& s : episode.steps) {
    if (s.view >= 0) path.centers_W.push_back(s.camera_W);
  }
  std::vector<Vec3d> all;
  for (const SE3& p : world.space->poses()) all.push_back(p.t());
  NGF_RETURN_IF_ERROR(io::WriteFileAtomic(
      out + "/trajectory.svg",
      active::TrajectorySvg(all, {path},
                            absl::StrFormat("scene %d: %s, top view", scene_id, policy.name()))));
  NGF_RETURN_IF_ERROR(io::WriteFileAtomic(out + "/episode.csv", active::FormatEpisodeCsv(episode)));
  NGF_RETURN_IF_ERROR(WriteSensorFrames(out, world, config, episode));
  if (args.GetBool("save")) NGF_RETURN_IF_ERROR(scene->Save(out + "/scene.ngfscene"));
  const active::EpisodeStep& last = episode.steps.back();
  std::cout << absl::StrFormat(
      "  after %d views: AP %.2f from %.2f at the start view; %d grasps (best score %.3f)\n"
      "  wrote %s/mesh_graspness.ply (%d triangles), mesh_rgb.ply, scene.ply (the true scene),\n"
      "  grasps.npy, grasps.ply, trajectory.svg, episode.csv and step_*_{depth,rgb}.png%s\n",
      last.views, 100 * last.score.graspnet.ap, 100 * episode.steps[0].score.graspnet.ap,
      grasps.size(), grasps.empty() ? 0.0 : grasps[0].score, out,
      scene->mesh() ? scene->mesh()->num_faces() : 0,
      args.GetBool("save") ? ", scene.ngfscene" : "");
  std::cout << absl::StrFormat("ngf demo: done in %.1f s, outputs in %s/\n", total.ElapsedSeconds(),
                               out);
  return absl::OkStatus();
}

}  // namespace

int RunDemoCommand(int argc, char** argv) {
  const absl::StatusOr<Args> parsed = Args::Parse(argc, argv, 2,
                                                  {{"out", StringFlag()},
                                                   {"objects", StringFlag()},
                                                   {"scene", IntFlag(100, 189)},
                                                   {"steps", IntFlag(0, 255)},
                                                   {"policy", StringFlag()},
                                                   {"graspness", StringFlag()},
                                                   {"graspness-model", StringFlag()},
                                                   {"graspness-runtime", StringFlag()},
                                                   {"sensor-seed", IntFlag(0, 1 << 30)},
                                                   {"save", BoolFlag()}});
  absl::Status st = parsed.status();
  if (st.ok() && parsed->GetBool("help")) {
    std::cout
        << "usage: ngf demo [--out DIR] [--scene ID] [--steps N] [--policy P]\n"
           "                [--graspness onnx|geometric] [--sensor-seed N] [--save] [--objects "
           "DIR]\n"
           "  The active loop on simulated test scene ID (default 100): the start view, then N\n"
           "  (default 10) next-best views chosen by P (default graspness_inconsistency; also\n"
           "  random, close_loop, affordance, activenerf, weight_entropy) on the 9-11 cm ring,\n"
           "  each mapped into the Neural Graspness Field, with grasps detected and scored\n"
           "  (AP) after every step. Writes the final mesh, grasps, trajectory.svg, episode.csv\n"
           "  and the sensor frames to DIR (default ngf_demo_out); --save adds scene.ngfscene.\n";
    return 0;
  }
  if (st.ok()) st = RunDemo(*parsed);
  if (st.ok()) return 0;
  std::cerr << "ngf demo: " << st.message() << "\n";
  return st.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

}  // namespace ngf::cli
