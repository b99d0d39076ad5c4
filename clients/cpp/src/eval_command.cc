// ngf eval: GraspNet-1Billion AP of a grasp dump on a simulated scene or on
// one view of a GraspNet-layout folder (graspnetAPI protocol, engine eval/).
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <string>

#include "absl/strings/str_format.h"
#include "ngf/cli/args.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/sim_setup.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/eval/evaluator.h"
#include "ngf/grasp/grasp.h"
#include "ngf/io/file.h"
#include "ngf/io/graspnet_scene.h"
#include "ngf/sim/perception_space.h"

namespace ngf::cli {
namespace {

constexpr const char* kUsage =
    "usage:\n"
    "  ngf eval --grasps FILE.npy --scene ID [--split seen|similar|novel] [--seed N]\n"
    "           [--objects DIR] [--frame world|camera --view N] [common flags]\n"
    "      Evaluate grasps on simulated scene ID (grasps in the world/table frame by\n"
    "      default; --frame camera: in the camera frame of perception-space view N).\n"
    "  ngf eval --grasps FILE.npy --graspnet-root DIR --scene ID --view N\n"
    "           [--camera realsense|kinect] [--models auto|dataset|library] [--objects DIR]\n"
    "           [--frame camera|world] [common flags]\n"
    "      Evaluate grasps on view N of a GraspNet-1Billion folder (real dataset or an\n"
    "      `ngf sim export-graspnet` export). Grasps are in that view's camera frame by\n"
    "      default, as graspnetAPI dumps are. Object meshes: DIR/models/NNN/nontextured.ply\n"
    "      when DIR/models exists (--models auto), else the ngf object library.\n"
    "common flags:\n"
    "  --per-object N   grasps kept per object (10 = graspnetAPI, 5 = active protocol)\n"
    "  --top-k N        precision@k for k = 1..N (default 50)\n"
    "  --show N         top grasps listed in the text summary (default 10)\n"
    "  --json           print the evaluation as JSON (AP, counts, precision table, grasps)\n"
    "  --lenient        read the file as graspnetAPI does (below) instead of refusing it\n"
    "  --contacts mesh|graspnet  contacts of the force-closure test: mesh (default) = exact,\n"
    "                   on the object mesh; graspnet = graspnetAPI's dex-net contacts on the\n"
    "                   object's SDF (DIR/models/NNN/textured.sdf, or computed from the mesh\n"
    "                   with SDFGen's 100^3 grid for library models and simulated scenes)\n"
    "FILE.npy is an (N,17) GraspNet grasp array (score, width, height, depth, R, t, object id).\n"
    "Widths above 0.1 m are clipped to 0.1 in both modes. By default (strict) one bad row\n"
    "fails the whole file with an error naming the row and field: a NaN or inf entry, a\n"
    "negative width, a reflected or non-orthonormal R. --lenient evaluates what graspnetAPI\n"
    "would: rows with a NaN or inf are skipped, negative widths become 0, a reflected R keeps\n"
    "its approach and closing columns (z = x cross y); it prints how many rows it skipped or\n"
    "changed (with --json, input_index then counts the rows kept). Non-orthonormal rotations\n"
    "are refused in both modes.\n";

// --scene takes any GraspNet-1Billion id with --graspnet-root, so its range is checked by the
// simulated path (SetUpScene) or the folder reader.
FlagSpecs EvalFlags() {
  return MergeFlags({SceneFlags(),
                     {{"grasps", StringFlag()},
                      {"scene", IntFlag(0, 9999)},
                      {"view", IntFlag(0, 9999)},
                      {"frame", StringFlag()},
                      {"graspnet-root", StringFlag()},
                      {"camera", StringFlag()},
                      {"models", StringFlag()},
                      {"per-object", IntFlag(1, 100000)},
                      {"top-k", IntFlag(1, 100000)},
                      {"show", IntFlag(0, 100000)},
                      {"json", BoolFlag()},
                      {"lenient", BoolFlag()},
                      {"contacts", StringFlag()}}});
}

int Fail(const absl::Status& st) { return FailCommand("eval", st); }

struct Prepared {
  eval::EvalScene scene;
  grasp::GraspGroup grasps_W;
  int scene_id = 0;
  int view = -1;  // -1: no view (sim scene in W)
  std::string source;
  std::string frame;
  SE3 T_W_F;  // the input grasps' frame F (the camera with --frame camera; else identity)
  grasp::LenientRepairs repairs;  // what --lenient changed
};

absl::StatusOr<int> GetNonNegativeInt(const Args& args, const std::string& key) {
  if (!args.Has(key)) return InvalidArgument("--", key, " is required");
  NGF_ASSIGN_OR_RETURN(const int64_t v, args.GetInt(key, 0));  // range checked by Parse
  return static_cast<int>(v);
}

absl::StatusOr<Prepared> Prepare(const Args& args, eval::ContactModel contacts) {
  if (!args.Has("grasps")) return InvalidArgument("--grasps FILE.npy is required");
  if (!args.Has("scene")) return InvalidArgument("--scene ID is required");
  const std::string path = args.GetString("grasps", "");
  NGF_RETURN_IF_ERROR(io::CheckRegularFile(path, "--grasps"));
  Prepared p;
  NGF_ASSIGN_OR_RETURN(grasp::GraspGroup grasps,
                       grasp::ReadGraspNpy(path,
                                           args.GetBool("lenient") ? grasp::GraspReadMode::kLenient
                                                                   : grasp::GraspReadMode::kStrict,
                                           &p.repairs));

  const bool folder = args.Has("graspnet-root");
  p.frame = args.GetString("frame", folder ? "camera" : "world");
  if (p.frame != "world" && p.frame != "camera") {
    return InvalidArgument("--frame must be world or camera, got '", p.frame, "'");
  }
  NGF_ASSIGN_OR_RETURN(p.scene_id, GetNonNegativeInt(args, "scene"));

  if (folder) {
    for (const char* f : {"split", "seed"}) {
      if (args.Has(f))
        return InvalidArgument("--", f, " applies to simulated scenes, not --graspnet-root");
    }
    const std::string root = args.GetString("graspnet-root", "");
    const std::string camera = args.GetString("camera", "realsense");
    NGF_ASSIGN_OR_RETURN(p.view, GetNonNegativeInt(args, "view"));
    auto reader = io::GraspNetSceneReader::Open(root, p.scene_id, camera);
    if (!reader.ok()) return Annotate(reader.status(), "--graspnet-root");
    NGF_ASSIGN_OR_RETURN(const GraspNetModels models, GraspNetModelLoaders(args, root));
    p.source = absl::StrFormat("%s (models from %s)",
                               io::GraspNetCameraDir(root, p.scene_id, camera), models.from);
    eval::EvalSceneOptions options;
    if (contacts == eval::ContactModel::kGraspNet) options.sdf_loader = models.sdfs;
    NGF_ASSIGN_OR_RETURN(
        p.scene, eval::EvalScene::FromGraspNetView(*reader, p.view, models.meshes, options));
    if (p.frame == "camera") p.T_W_F = *p.scene.camera_pose();
    p.grasps_W = grasps.Transformed(p.T_W_F);
    return p;
  }

  for (const char* f : {"camera", "models"}) {
    if (args.Has(f)) return InvalidArgument("--", f, " applies only with --graspnet-root");
  }
  NGF_ASSIGN_OR_RETURN(SimSetup setup, SetUpScene(args));
  p.source = absl::StrFormat("simulated scene %d (%s objects, seed %d)", setup.scene.scene_id,
                             sim::SplitName(setup.scene.split), setup.scene.seed);
  eval::EvalSceneOptions options;
  if (contacts == eval::ContactModel::kGraspNet) options.sdf_loader = eval::ComputedSdfLoader();
  SE3 T_W_C;
  if (p.frame == "camera") {
    NGF_ASSIGN_OR_RETURN(p.view, GetNonNegativeInt(args, "view"));
    NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
    auto pose = space.Pose(p.view);
    if (!pose.ok()) return Annotate(pose.status(), "--view");
    T_W_C = *pose;
    options.crop_frame_W = T_W_C;  // crop in camera axes, as graspnetAPI does
  } else if (args.Has("view")) {
    return InvalidArgument("--view applies to simulated scenes only with --frame camera");
  }
  NGF_ASSIGN_OR_RETURN(p.scene, eval::EvalScene::FromSimWorld(*setup.world, options));
  if (p.frame == "camera") p.T_W_F = T_W_C;
  p.grasps_W = grasps.Transformed(p.T_W_F);
  return p;
}

}  // namespace

int RunEvalCommand(int argc, char** argv) {
  const absl::StatusOr<Args> parsed = Args::Parse(argc, argv, 2, EvalFlags());
  if (!parsed.ok()) return Fail(parsed.status());
  const Args& args = *parsed;
  if (args.GetBool("help")) {
    std::cout << kUsage;
    return 0;
  }
  if (argc <= 2) {
    std::cerr << kUsage;
    return 2;
  }

  eval::EvalConfig config;
  auto per_object = args.GetInt("per-object", config.max_grasps_per_object);
  if (!per_object.ok()) return Fail(per_object.status());
  config.max_grasps_per_object = static_cast<int>(*per_object);
  auto top_k = args.GetInt("top-k", config.top_k);
  if (!top_k.ok()) return Fail(top_k.status());
  config.top_k = static_cast<int>(*top_k);
  auto show = args.GetInt("show", 10);
  if (!show.ok()) return Fail(show.status());

  Timer setup_timer;
  auto contacts = eval::ParseContactModel(args.GetString("contacts", "mesh"));
  if (!contacts.ok()) return Fail(Annotate(contacts.status(), "--contacts"));
  config.contacts = *contacts;
  auto prepared = Prepare(args, config.contacts);
  if (!prepared.ok()) return Fail(prepared.status());
  const double setup_s = setup_timer.ElapsedSeconds();
  Timer eval_timer;
  auto result = eval::EvaluateGrasps(prepared->scene, prepared->grasps_W, config);
  if (!result.ok()) {
    return Fail(Annotate(result.status(), "--grasps " + args.GetString("grasps", "")));
  }
  const double eval_s = eval_timer.ElapsedSeconds();

  if (args.GetBool("json")) {
    eval::EvalJsonOptions json_options;
    json_options.T_out_W = prepared->T_W_F.inverse();  // the records in the input's frame
    io::Json j = eval::FrameEvaluationToJson(*result, json_options);
    j["scene_id"] = prepared->scene_id;
    j["view"] = prepared->view;
    j["source"] = prepared->source;
    if (args.GetBool("lenient")) {
      io::Json l;
      l["skipped_non_finite"] = static_cast<uint64_t>(prepared->repairs.skipped_non_finite);
      l["widths_clipped"] = static_cast<uint64_t>(prepared->repairs.widths_clipped);
      l["rotations_unreflected"] = static_cast<uint64_t>(prepared->repairs.rotations_unreflected);
      j["lenient"] = std::move(l);
    }
    j["frame"] = prepared->frame;
    j["grasps_file"] = args.GetString("grasps", "");
    j["max_grasps_per_object"] = config.max_grasps_per_object;
    j["contacts"] = eval::ContactModelName(config.contacts);
    io::Json::Array ids;
    for (const eval::EvalObject& o : prepared->scene.objects()) ids.push_back(o.object_id);
    j["object_ids"] = io::Json(std::move(ids));
    j["setup_s"] = setup_s;
    j["eval_s"] = eval_s;
    std::cout << j.Dump(1) << "\n";
    return 0;
  }
  std::cout << absl::StrFormat(
      "%s%s: %d objects; grasps %s (%s frame); %d per object, top %d; %s contacts\n",
      prepared->source,
      prepared->view >= 0 ? absl::StrFormat(", view %d", prepared->view) : std::string(),
      prepared->scene.num_objects(), args.GetString("grasps", ""), prepared->frame,
      config.max_grasps_per_object, config.top_k, eval::ContactModelName(config.contacts));
  if (args.GetBool("lenient")) {
    const grasp::LenientRepairs& l = prepared->repairs;
    std::cout << absl::StrFormat(
        "lenient: %d rows skipped (non-finite), %d widths clipped to 0, %d reflected rotations "
        "read by their approach and closing axes\n",
        l.skipped_non_finite, l.widths_clipped, l.rotations_unreflected);
  }
  std::cout << eval::FormatEvaluationSummary(*result, static_cast<size_t>(*show));
  std::cout << absl::StrFormat("evaluated in %.3f s (scene set-up %.2f s)\n", eval_s, setup_s);
  return 0;
}

}  // namespace ngf::cli
