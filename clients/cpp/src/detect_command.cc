// `ngf detect`: maps views into a Neural Graspness Field (a simulated scene, a GraspNet-1Billion
// folder, or a saved scene) and detects 6-DoF grasps on its mesh (Scene::Detect); writes the
// grasps as a graspnetAPI .npy and a PLY of gripper meshes over the scene mesh.
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/map_setup.h"
#include "ngf/cli/sim_setup.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/eval/detection_score.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/io/file.h"
#include "ngf/io/graspnet_scene.h"
#include "ngf/scene/scene.h"
#include "ngf/sim/ground_truth_mesh.h"

namespace ngf::cli {
namespace {

constexpr char kUsage[] =
    "usage: ngf detect [scene flags] [--views LIST | --walk START:STEPS | --even N | --all]\n"
    "                  [--graspness onnx|gt|geometric] [map flags, see ngf map --help]\n"
    "       ngf detect --graspnet ROOT --scene ID [--camera realsense] --views LIST\n"
    "       ngf detect --load FILE.ngfscene [--graspness onnx|geometric|none]\n"
    "  options: [--out DIR] [--frame table|camera] [--camera-view N] [--threshold T]\n"
    "           [--seeds N] [--cone DEG] [--no-nms] [--ply-grasps N] [--eval] [--ceiling]\n"
    "           [--graspness-weight W] [--smooth-normals | --face-normals]\n"
    "  Maps the views (default: view 0 and a 10-step ring walk of simulated scene --scene;\n"
    "  with --graspnet the RealSense views LIST of a GraspNet-1Billion folder with their\n"
    "  camera poses, at 1/--downsample (default 2); with --load a saved scene as is),\n"
    "  then detects grasps on the field's mesh: vertices with graspness >= T (0.1),\n"
    "  farthest-point sampled to N seeds (1024), per seed the best collision-free antipodal\n"
    "  grasp over the template views within DEG (30) of the normal x 12 angles x 4 depths,\n"
    "  pose NMS. Writes DIR (default ngf_detect_out)/grasps.npy (N x 17 graspnetAPI rows, in\n"
    "  the table frame, or with --frame camera in the camera frame of view --camera-view:\n"
    "  the folder's view with --graspnet, else the perception-space view; default the last\n"
    "  mapped view), grasps.ply (scene mesh + the best --ply-grasps (50)\n"
    "  grippers) and mesh_graspness.ply. --eval scores the grasps (simulated scene, or\n"
    "  GraspNet folder with annotations: view --camera-view, models --models auto|dataset|\n"
    "  library as in ngf eval) with the graspnetAPI and the\n"
    "  5-per-object protocols; --ceiling (simulated scenes) also detects on the true mesh\n"
    "  with ground-truth graspness and scores that: the detector's ceiling.\n";

int Fail(const absl::Status& st) { return FailCommand("detect", st); }

FlagSpecs DetectFlags() {
  return MergeFlags({SceneFlags(),
                     MapFlags(),
                     {{"out", StringFlag()},
                      {"load", StringFlag()},
                      {"graspnet", StringFlag()},
                      {"camera", StringFlag()},
                      {"models", StringFlag()},
                      {"frame", StringFlag()},
                      {"camera-view", IntFlag(0, 255)},
                      {"threshold", NumberFlag(0, 1)},
                      {"seeds", IntFlag(1, 1000000)},
                      {"cone", NumberFlag(0, 90)},
                      {"no-nms", BoolFlag()},
                      {"smooth-normals", BoolFlag()},
                      {"face-normals", BoolFlag()},
                      {"graspness-weight", NumberFlag(0, 1)},
                      {"robust-offset", NumberFlag(0, 0.05)},
                      {"ply-grasps", IntFlag(0, 100000)},
                      {"eval", BoolFlag()},
                      {"ceiling", BoolFlag()}}});
}

absl::StatusOr<grasp::DetectionConfig> DetectionConfigFromArgs(const Args& args) {
  grasp::DetectionConfig c;
  NGF_ASSIGN_OR_RETURN(const double t, args.GetDouble("threshold", c.seeds.threshold));
  c.seeds.threshold = static_cast<float>(t);
  NGF_ASSIGN_OR_RETURN(const int64_t n, args.GetInt("seeds", c.seeds.max_seeds));
  c.seeds.max_seeds = static_cast<int>(n);
  NGF_ASSIGN_OR_RETURN(c.detector.approach_cone_deg,
                       args.GetDouble("cone", c.detector.approach_cone_deg));
  c.detector.apply_nms = !args.GetBool("no-nms");
  if (args.GetBool("smooth-normals")) c.detector.smooth_contact_normals = true;
  if (args.GetBool("face-normals")) c.detector.smooth_contact_normals = false;
  NGF_ASSIGN_OR_RETURN(c.detector.robust_offset_m,
                       args.GetDouble("robust-offset", c.detector.robust_offset_m));
  NGF_ASSIGN_OR_RETURN(c.detector.graspness_weight,
                       args.GetDouble("graspness-weight", c.detector.graspness_weight));
  NGF_RETURN_IF_ERROR(c.Validate());
  return c;
}

// What was mapped, and how to reach the truth for scoring.
struct DetectSource {
  std::unique_ptr<scene::Scene> scene;
  std::vector<int> views;
  std::vector<SE3> view_poses;                         // T_W_C of `views`
  std::optional<SimSetup> sim;                         // a simulated scene
  std::shared_ptr<const sim::SceneGroundTruth> truth;  // its labels, when built
  std::optional<io::GraspNetSceneReader> graspnet;     // a GraspNet folder
  std::string graspnet_root;
};

absl::StatusOr<DetectSource> MapSimulated(const Args& args) {
  DetectSource src;
  NGF_ASSIGN_OR_RETURN(MapInputs in, MapInputsFromArgs(args, {0, 10}));
  NGF_ASSIGN_OR_RETURN(MappingSession m, RunMapping("detect", args, in, std::cout));
  src.scene = std::move(m.scene);
  src.truth = m.grasp.ground_truth;
  src.views = in.views;
  for (int v : in.views) src.view_poses.push_back(in.space.pose(v));
  src.sim = std::move(in.setup);
  return src;
}

absl::StatusOr<DetectSource> MapGraspNet(const Args& args) {
  DetectSource src;
  src.graspnet_root = args.GetString("graspnet", "");
  NGF_ASSIGN_OR_RETURN(const int64_t scene_id, args.GetInt("scene", 100));
  NGF_ASSIGN_OR_RETURN(io::GraspNetSceneReader reader,
                       io::GraspNetSceneReader::Open(src.graspnet_root, static_cast<int>(scene_id),
                                                     args.GetString("camera", "realsense")));
  NGF_ASSIGN_OR_RETURN(src.views, args.GetIntList("views", {0}));
  NGF_ASSIGN_OR_RETURN(const int64_t ds, args.GetInt("downsample", 2));
  NGF_ASSIGN_OR_RETURN(const auto model, GraspnessModelFromArgs(args));
  NGF_ASSIGN_OR_RETURN(const scene::SceneConfig config, SceneConfigFromArgs(args));
  NGF_ASSIGN_OR_RETURN(src.scene, scene::Scene::Create(config, model));
  std::cout << absl::StrFormat("ngf detect: GraspNet scene %d (%s), %d views, graspness %s\n",
                               scene_id, reader.meta().camera, src.views.size(),
                               model ? model->name() : "none");
  for (size_t i = 0; i < src.views.size(); ++i) {
    const int v = src.views[i];
    if (v < 0 || v >= reader.meta().num_views()) {
      return InvalidArgument("--views: view ", v, " is not in [0, ", reader.meta().num_views(),
                             ")");
    }
    NGF_ASSIGN_OR_RETURN(io::GraspNetView view, reader.ReadView(v));
    RgbdFrame full;
    full.intrinsics = reader.meta().intrinsics;
    full.T_W_C = reader.meta().T_W_C(v);
    full.depth_m = std::move(view.depth_m);
    full.rgb = std::move(view.rgb);
    NGF_ASSIGN_OR_RETURN(const RgbdFrame frame, DecimateFrame(full, static_cast<int>(ds)));
    NGF_ASSIGN_OR_RETURN(const scene::SceneObserveStats s, src.scene->Observe(frame));
    PrintObserveLine(std::cout, static_cast<int>(i), v, s);
    src.view_poses.push_back(frame.T_W_C);
  }
  src.graspnet = std::move(reader);
  return src;
}

absl::StatusOr<DetectSource> LoadSaved(const Args& args) {
  DetectSource src;
  NGF_ASSIGN_OR_RETURN(const auto model, GraspnessModelFromArgs(args));
  NGF_ASSIGN_OR_RETURN(src.scene, scene::Scene::Load(args.GetString("load", ""), model));
  std::cout << absl::StrFormat("ngf detect: loaded %s (%d views)\n", args.GetString("load", ""),
                               src.scene->num_views());
  if ((args.GetBool("eval") || args.GetBool("ceiling")) && !args.Has("scene")) {
    return InvalidArgument(
        "--eval and --ceiling of a loaded scene need --scene ID (the simulated "
        "scene it was mapped from)");
  }
  if (args.Has("scene")) {
    NGF_ASSIGN_OR_RETURN(SimSetup setup, SetUpScene(args));  // the truth to score against
    src.sim = std::move(setup);
  }
  return src;
}

// The frame the .npy is written in: T_C_W of --camera-view (default the last mapped view).
absl::StatusOr<std::optional<SE3>> CameraFrame(const Args& args, const DetectSource& src) {
  if (args.GetString("frame", "table") == "table") return std::optional<SE3>();
  if (args.Has("camera-view")) {
    NGF_ASSIGN_OR_RETURN(const int64_t v, args.GetInt("camera-view", 0));
    if (src.graspnet) {
      if (v >= src.graspnet->meta().num_views()) {
        return InvalidArgument("--camera-view ", v, " is not a view of the GraspNet scene");
      }
      return std::optional<SE3>(src.graspnet->meta().T_W_C(static_cast<int>(v)));
    }
    NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
    NGF_ASSIGN_OR_RETURN(const SE3 T_W_C, space.Pose(static_cast<int>(v)));
    return std::optional<SE3>(T_W_C);
  }
  if (src.view_poses.empty()) {
    return InvalidArgument("--frame camera of a loaded scene needs --camera-view N");
  }
  return std::optional<SE3>(src.view_poses.back());
}

// The truth of the source for --eval: the simulated world, or view --camera-view of a GraspNet
// folder with its annotations.
absl::StatusOr<eval::EvalScene> TruthForEval(const Args& args, const DetectSource& src) {
  if (src.sim) return eval::EvalScene::FromSimWorld(*src.sim->world);
  if (src.graspnet) {
    NGF_ASSIGN_OR_RETURN(const int64_t v, args.GetInt("camera-view", src.views.back()));
    NGF_ASSIGN_OR_RETURN(const GraspNetModels models,
                         GraspNetModelLoaders(args, src.graspnet_root));
    return eval::EvalScene::FromGraspNetView(*src.graspnet, static_cast<int>(v), models.meshes);
  }
  return InvalidArgument(
      "--eval needs the truth: a simulated scene (--scene) or a GraspNet folder");
}

void PrintDetectionStats(const std::string& what, const grasp::DetectionStats& s) {
  std::cout << absl::StrFormat(
      "%s: %d seeds, %ld candidates, %ld antipodal, %ld collision checks, %d grasps (%d before "
      "NMS); %.1f ms = seeds %.1f + build %.1f + candidates %.1f + collision %.1f + NMS %.1f\n",
      what, s.detect.seeds, s.detect.candidates, s.detect.antipodal, s.detect.collision_checks,
      s.detect.grasps, s.detect.grasps_before_nms, s.total_ms, s.seeds_ms, s.build_ms,
      s.detect.candidates_ms, s.detect.collision_ms, s.detect.nms_ms);
}

// --ceiling: the same detector on the true mesh with ground-truth graspness.
absl::Status RunCeiling(const Args& args, DetectSource& src, const grasp::DetectionConfig& config,
                        const eval::EvalScene& truth_scene) {
  if (!src.sim) return InvalidArgument("--ceiling needs a simulated scene");
  if (src.truth == nullptr) {
    sim::GroundTruthConfig cfg;
    cfg.cache_dir = args.GetString("cache", sim::DefaultCacheDir());
    NGF_ASSIGN_OR_RETURN(src.truth, sim::SceneGroundTruth::Build(*src.sim->world, cfg));
  }
  NGF_ASSIGN_OR_RETURN(const auto mesh, sim::GroundTruthGraspnessMesh(*src.sim->world, *src.truth));
  grasp::DetectionStats stats;
  NGF_ASSIGN_OR_RETURN(const grasp::GraspGroup grasps, grasp::DetectGrasps(mesh, config, &stats));
  PrintDetectionStats("ceiling (true mesh, true graspness)", stats);
  NGF_ASSIGN_OR_RETURN(const eval::DetectionScore score, eval::ScoreDetection(truth_scene, grasps));
  std::cout << "ceiling: " << eval::FormatDetectionScore(score) << "\n";
  return absl::OkStatus();
}

absl::Status Run(const Args& args) {
  const std::string out = args.GetString("out", "ngf_detect_out");
  NGF_RETURN_IF_ERROR(Annotate(io::EnsureDirectory(out), "--out"));
  NGF_ASSIGN_OR_RETURN(const grasp::DetectionConfig config, DetectionConfigFromArgs(args));
  NGF_ASSIGN_OR_RETURN(const int64_t ply_grasps, args.GetInt("ply-grasps", 50));
  const std::string frame = args.GetString("frame", "table");
  if (frame != "table" && frame != "camera") {
    return InvalidArgument("--frame must be table or camera, got '", frame, "'");
  }
  if (args.Has("load") + args.Has("graspnet") > 1) {
    return InvalidArgument("give at most one of --load and --graspnet");
  }
  DetectSource src;
  if (args.Has("load")) {
    NGF_ASSIGN_OR_RETURN(src, LoadSaved(args));
  } else if (args.Has("graspnet")) {
    NGF_ASSIGN_OR_RETURN(src, MapGraspNet(args));
  } else {
    NGF_ASSIGN_OR_RETURN(src, MapSimulated(args));
  }
  NGF_ASSIGN_OR_RETURN(const std::optional<SE3> T_W_C, CameraFrame(args, src));
  grasp::DetectionStats stats;
  NGF_ASSIGN_OR_RETURN(const grasp::GraspGroup grasps_W, src.scene->Detect(config, &stats));
  PrintDetectionStats("ngf detect", stats);
  const grasp::GraspGroup written = T_W_C ? grasps_W.Transformed(T_W_C->inverse()) : grasps_W;
  NGF_RETURN_IF_ERROR(grasp::WriteGraspNpy(out + "/grasps.npy", written));
  NGF_RETURN_IF_ERROR(
      WriteGraspsPly(out + "/grasps.ply", *src.scene, grasps_W, static_cast<size_t>(ply_grasps)));
  NGF_RETURN_IF_ERROR(
      src.scene->ExportMeshPly(out + "/mesh_graspness.ply", scene::MeshColoring::kGraspness));
  std::cout << absl::StrFormat("ngf detect: %d grasps (%s frame) -> %s/grasps.npy, grasps.ply\n",
                               written.size(), T_W_C ? "camera" : "table", out);
  if (args.GetBool("eval") || args.GetBool("ceiling")) {
    NGF_ASSIGN_OR_RETURN(const eval::EvalScene truth, TruthForEval(args, src));
    NGF_ASSIGN_OR_RETURN(const eval::DetectionScore score, eval::ScoreDetection(truth, grasps_W));
    std::cout << "ngf detect: " << eval::FormatDetectionScore(score) << "\n";
    if (args.GetBool("ceiling")) NGF_RETURN_IF_ERROR(RunCeiling(args, src, config, truth));
  }
  return absl::OkStatus();
}

}  // namespace

int RunDetectCommand(int argc, char** argv) {
  const absl::StatusOr<Args> parsed = Args::Parse(argc, argv, 2, DetectFlags());
  if (!parsed.ok()) return Fail(parsed.status());
  if (parsed->GetBool("help")) {
    std::cout << kUsage;
    return 0;
  }
  const absl::Status st = Run(*parsed);
  return st.ok() ? 0 : Fail(st);
}

}  // namespace ngf::cli
