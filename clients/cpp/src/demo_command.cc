// ngf demo: the README's first command, end to end on a simulated test-seen
// scene: generate the scene, compute its grasp ground truth (cached), render
// the start view and a short random walk on the 9–11 cm ring with the
// RealSense model, map every view into the Neural Graspness Field (phase A,
// phase B, mesh refresh), and write the sensor PNGs, the rendered views, the
// graspness-coloured mesh, the true scene mesh and the scene state. Later
// issues extend it with next-best-view planning and grasp detection.
#include <filesystem>
#include <iostream>

#include "absl/strings/str_format.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/map_setup.h"
#include "ngf/cli/sim_setup.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/eval/detection_score.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/grasp/grasp.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"
#include "ngf/io/ply.h"
#include "ngf/sim/perception_space.h"

namespace ngf::cli {

int RunDemoCommand(int argc, char** argv) {
  auto fail = [](const absl::Status& st) {
    std::cerr << "ngf demo: " << st.message() << "\n";
    return st.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
  };
  const absl::StatusOr<Args> parsed =
      Args::Parse(argc, argv, 2, MergeFlags({SceneFlags(), MapFlags(), {{"out", StringFlag()}}}));
  if (!parsed.ok()) return fail(parsed.status());
  const Args& args = *parsed;
  if (args.GetBool("help")) {
    std::cout
        << "usage: ngf demo [--out DIR] [--scene ID] [--seed N] [--walk START:STEPS]\n"
           "                [--graspness onnx|gt|geometric|none] [map flags, see ngf map --help]\n"
           "  Generates simulated test-seen scene 100, renders view 0 and a 3-step\n"
           "  random walk (default), maps them into a Neural Graspness Field and writes\n"
           "  sensor PNGs, rendered views, mesh_graspness.ply, mesh_rgb.ply, scene.ply\n"
           "  (the true scene) and scene.ngfscene to DIR (default ngf_demo_out).\n";
    return 0;
  }
  Timer total;
  auto in = MapInputsFromArgs(args, {0, 3});
  if (!in.ok()) return fail(in.status());
  const SimSetup& setup = in->setup;
  const std::string out = args.GetString("out", "ngf_demo_out");
  if (auto st = io::EnsureDirectory(out); !st.ok()) return fail(Annotate(st, "--out"));

  const auto& sc = setup.scene;
  std::cout << absl::StrFormat("ngf demo: scene %d (%s objects), %d objects placed in %.3f s\n",
                               sc.scene_id, sim::SplitName(sc.split), sc.objects.size(),
                               setup.generate_s);
  for (const auto& o : sc.objects) {
    auto info = setup.library->Info(o.object_id);
    std::cout << absl::StrFormat("  object %2d %-22s at [%+.3f %+.3f %+.3f] m\n", o.object_id,
                                 info.ok() ? (*info)->name : "?", o.T_W_O.t().x(), o.T_W_O.t().y(),
                                 o.T_W_O.t().z());
  }
  std::cout << "  grasp ground truth (labels are computed once, then cached) and mapping...\n"
            << std::flush;
  auto session = RunMapping("demo", args, *in, std::cout);
  if (!session.ok()) return fail(session.status());
  const std::unique_ptr<scene::Scene>& scene = session->scene;
  // Sensor frames of the trajectory as PNGs (what a RealSense would deliver).
  const sim::RgbdSensor sensor_model(session->sensor);
  for (int v : in->views) {
    auto frame = sensor_model.Render(*setup.world, in->space.pose(v), static_cast<uint64_t>(v));
    if (!frame.ok()) return fail(frame.status());
    const std::string stem = absl::StrFormat("%s/sensor_%04d", out, v);
    for (auto st : {io::WriteDepthPng(stem + "_depth.png", frame->depth_m),
                    io::WriteColorPng(stem + "_rgb.png", frame->rgb),
                    io::WriteLabelPng(stem + "_label.png", frame->label)}) {
      if (!st.ok()) return fail(st);
    }
  }
  if (auto st = WriteMappingOutputs(out, *scene, in->views, session->result); !st.ok())
    return fail(st);
  if (auto st = io::WritePly(out + "/scene.ply", setup.world->SceneMesh(true)); !st.ok()) {
    return fail(st);
  }
  if (auto st = scene->Save(out + "/scene.ngfscene"); !st.ok()) return fail(st);
  // Grasps on the field's mesh, scored against the simulator's truth.
  grasp::DetectionStats detect_stats;
  auto grasps = scene->Detect({}, &detect_stats);
  if (!grasps.ok()) return fail(grasps.status());
  for (auto st : {grasp::WriteGraspNpy(out + "/grasps.npy", *grasps),
                  WriteGraspsPly(out + "/grasps.ply", *scene, *grasps, 50)}) {
    if (!st.ok()) return fail(st);
  }
  auto truth = eval::EvalScene::FromSimWorld(*setup.world);
  if (!truth.ok()) return fail(truth.status());
  auto score = eval::ScoreDetection(*truth, *grasps);
  if (!score.ok()) return fail(score.status());
  std::cout << absl::StrFormat("  detect: %d seeds, %d grasps in %.0f ms; %s\n",
                               detect_stats.detect.seeds, grasps->size(), detect_stats.total_ms,
                               eval::FormatDetectionScore(*score));
  std::cout << absl::StrFormat(
      "  wrote %s/mesh_graspness.ply (%d triangles), mesh_rgb.ply, scene.ply, scene.ngfscene,\n"
      "  grasps.npy, grasps.ply, sensor_*.png and view_*_{depth,rgb,graspness}.png\n",
      out, scene->mesh() ? scene->mesh()->num_faces() : 0);
  std::cout << absl::StrFormat("ngf demo: done in %.1f s, outputs in %s/\n", total.ElapsedSeconds(),
                               out);
  return 0;
}

}  // namespace ngf::cli
