// ngf sim scene | views | render | export-graspnet | check-models
#include <algorithm>
#include <filesystem>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/progress.h"
#include "ngf/cli/sim_setup.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"
#include "ngf/io/ply.h"
#include "ngf/sim/graspnet_export.h"
#include "ngf/sim/graspnet_models.h"
#include "ngf/sim/perception_space.h"

namespace ngf::cli {
namespace {

constexpr const char* kUsage =
    "usage:\n"
    "  ngf sim scene  [--scene ID] [--split seen|similar|novel] [--seed N] [--ply FILE] [--json]\n"
    "      Generate a scene and print its objects and poses (T_W_O, row-major 4x4).\n"
    "  ngf sim views  [--json]\n"
    "      Print the 256 perception-space camera poses (T_W_C) and their 9-11 cm ring neighbours.\n"
    "  ngf sim render [scene flags] [--views 0,10,20-22] [--out DIR] [--downsample F]\n"
    "                 [--no-noise] [--sensor-seed N]\n"
    "      Render depth (uint16 mm), colour and label PNGs of perception-space views.\n"
    "  ngf sim export-graspnet [scene flags] --root DIR [--views LIST] [--downsample F]\n"
    "                 [--no-noise] [--no-models]\n"
    "      Write the scene as a GraspNet-1Billion folder that graspnetAPI's GraspNetEval\n"
    "      reads: DIR/scenes/scene_XXXX/realsense (annotations of all 256 views, images of\n"
    "      --views or all), DIR/scenes/scene_XXXX/scene.ply, and DIR/models/NNN/\n"
    "      {nontextured.ply, textured.obj, textured.sdf} of the scene's objects (SDFGen's\n"
    "      100^3 grid; folders built from the same mesh are reused; --no-models skips them).\n"
    "  ngf sim check-models --root DIR [--ids LIST]\n"
    "      Read and check DIR/models/NNN/{nontextured.ply, textured.obj, textured.sdf} (every\n"
    "      NNN folder unless --ids): the files parse, the SDF is on SDFGen's grid for the mesh\n"
    "      (100^3, dx = longest side / 90), its signs agree with the mesh off the surface and\n"
    "      its values with the exact distance near it. Exit status 1 when any model fails.\n"
    "scene flags: --scene ID (default 100; 0-99 train, 100-129 test-seen, 130-159\n"
    "  test-similar, 160-189 test-novel), --split, --seed, --objects DIR\n";

// The flags of each subcommand.
FlagSpecs SubcommandFlags(const std::string& sub) {
  if (sub == "scene") {
    return MergeFlags({SceneFlags(), {{"json", BoolFlag()}, {"ply", StringFlag()}}});
  }
  if (sub == "views") return {{"json", BoolFlag()}};
  if (sub == "check-models") {
    return {{"root", StringFlag()}, {"ids", IntListFlag(0, 999, 1000)}};
  }
  if (sub == "render") {
    return MergeFlags({SceneFlags(),
                       SensorFlags(),
                       {{"views", IntListFlag(0, 255, 256)}, {"out", StringFlag()}}});
  }
  return MergeFlags(
      {SceneFlags(),
       SensorFlags(),
       {{"views", IntListFlag(0, 255, 256)}, {"root", StringFlag()}, {"no-models", BoolFlag()}}});
}

int Fail(const std::string& sub, const absl::Status& st) {
  return FailCommand(absl::StrCat("sim ", sub), st);
}

int SceneCommand(const Args& args) {
  auto setup = SetUpScene(args);
  if (!setup.ok()) return Fail("scene", setup.status());
  if (args.Has("ply")) {
    const std::string path = args.GetString("ply", "scene.ply");
    if (auto st = io::CheckOutputFile(path); !st.ok()) return Fail("scene", Annotate(st, "--ply"));
    if (auto st = io::WritePly(path, setup->world->SceneMesh(true)); !st.ok()) {
      return Fail("scene", st);
    }
  }
  if (args.GetBool("json")) {
    io::Json j = SceneToJson(setup->scene, *setup->library);
    j["generate_s"] = setup->generate_s;
    std::cout << j.Dump(2) << "\n";
    return 0;
  }
  const auto& sc = setup->scene;
  std::cout << absl::StrFormat("scene %d (%s objects, seed %d): %d objects, generated in %.3f s\n",
                               sc.scene_id, sim::SplitName(sc.split), sc.seed, sc.objects.size(),
                               setup->generate_s);
  for (const auto& o : sc.objects) {
    auto info = setup->library->Info(o.object_id);
    const Vec3d t = o.T_W_O.t();
    std::cout << absl::StrFormat("  %2d %-22s t=[%+.4f %+.4f %+.4f]\n", o.object_id,
                                 info.ok() ? (*info)->name : "?", t.x(), t.y(), t.z());
  }
  return 0;
}

int ViewsCommand(const Args& args) {
  auto space = sim::PerceptionSpace::Create();
  if (!space.ok()) return Fail("views", space.status());
  size_t min_n = 1000, max_n = 0, sum_n = 0, five = 0;
  io::Json::Array views;
  for (int i = 0; i < space->size(); ++i) {
    const auto n = space->Neighbors(i);
    min_n = std::min(min_n, n.size());
    max_n = std::max(max_n, n.size());
    sum_n += n.size();
    five += n.size() >= 5;
    if (args.GetBool("json")) {
      io::Json v;
      v["index"] = i;
      v["ring"] = space->ring_of(i);
      io::Json::Array m;
      const Mat4d T = space->pose(i).matrix();
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) m.push_back(T(r, c));
      }
      v["T_W_C"] = io::Json(std::move(m));
      io::Json::Array nb;
      for (int j : n) nb.push_back(j);
      v["ring_neighbors"] = io::Json(std::move(nb));
      views.push_back(std::move(v));
    }
  }
  if (args.GetBool("json")) {
    io::Json j;
    j["views"] = io::Json(std::move(views));
    std::cout << j.Dump(1) << "\n";
    return 0;
  }
  std::cout << absl::StrFormat(
      "%d views on %d rings, radius %.2f m around [%.2f %.2f %.2f]\n"
      "ring neighbours (camera centres 9-11 cm apart): min %d, mean %.2f, max %d; "
      "%d views have >= 5\n",
      space->size(), space->config().num_rings, space->config().radius_m,
      space->config().target_W.x(), space->config().target_W.y(), space->config().target_W.z(),
      min_n, static_cast<double>(sum_n) / space->size(), max_n, five);
  return 0;
}

int RenderCommand(const Args& args) {
  auto setup = SetUpScene(args);
  if (!setup.ok()) return Fail("render", setup.status());
  auto cfg = SensorConfigFromArgs(args);
  if (!cfg.ok()) return Fail("render", cfg.status());
  auto views = args.GetIntList("views", {0});
  if (!views.ok()) return Fail("render", views.status());
  auto space = sim::PerceptionSpace::Create();
  if (!space.ok()) return Fail("render", space.status());
  const std::string out = args.GetString("out", "ngf_render");
  if (auto st = io::EnsureDirectory(out); !st.ok()) return Fail("render", Annotate(st, "--out"));
  const sim::RgbdSensor sensor(*cfg);
  Progress progress("render", static_cast<int>(views->size()));
  int done = 0;
  for (int v : *views) {
    auto pose = space->Pose(v);
    if (!pose.ok()) return Fail("render", pose.status());
    Timer t;
    auto frame = sensor.Render(*setup->world, *pose, v);
    if (!frame.ok()) return Fail("render", frame.status());
    const double ms = t.ElapsedMs();
    const std::string stem = absl::StrFormat("%s/%04d", out, v);
    for (auto st : {io::WriteDepthPng(stem + "_depth.png", frame->depth_m),
                    io::WriteColorPng(stem + "_rgb.png", frame->rgb),
                    io::WriteLabelPng(stem + "_label.png", frame->label)}) {
      if (!st.ok()) return Fail("render", st);
    }
    progress.Update(++done);
    std::cout << absl::StrFormat("view %d: %dx%d rendered in %.1f ms -> %s_{depth,rgb,label}.png\n",
                                 v, cfg->intrinsics.width, cfg->intrinsics.height, ms, stem);
  }
  return 0;
}

int ExportCommand(const Args& args) {
  if (!args.Has("root")) {
    return Fail("export-graspnet", InvalidArgument("--root DIR is required"));
  }
  auto setup = SetUpScene(args);
  if (!setup.ok()) return Fail("export-graspnet", setup.status());
  auto cfg = SensorConfigFromArgs(args);
  if (!cfg.ok()) return Fail("export-graspnet", cfg.status());
  auto views = args.GetIntList("views", {});
  if (!views.ok()) return Fail("export-graspnet", views.status());
  auto space = sim::PerceptionSpace::Create();
  if (!space.ok()) return Fail("export-graspnet", space.status());
  const std::string root = args.GetString("root", "");
  const sim::RgbdSensor sensor(*cfg);
  Progress progress("export", views->empty() ? space->size() : static_cast<int>(views->size()));
  Timer t;
  auto st = sim::ExportGraspNetScene(*setup->world, *space, sensor, root, *views,
                                     [&](int done, int) { progress.Update(done); });
  if (!st.ok()) return Fail("export-graspnet", st);
  const std::string scene_dir =
      absl::StrFormat("%s/scenes/scene_%04d", root, setup->scene.scene_id);
  if (auto s = io::WritePly(scene_dir + "/scene.ply", setup->world->SceneMesh(true)); !s.ok()) {
    return Fail("export-graspnet", s);
  }
  const double scene_s = t.ElapsedSeconds();
  std::string models_note = "models not written (--no-models)";
  if (!args.GetBool("no-models")) {
    std::vector<int> ids;
    for (const sim::SceneObject& o : setup->scene.objects) ids.push_back(o.object_id);
    Timer tm;
    auto stats = sim::ExportGraspNetModels(*setup->library, root, ids);
    if (!stats.ok()) return Fail("export-graspnet", stats.status());
    models_note = absl::StrFormat("models: %d written, %d reused in %.2f s -> %s/models",
                                  stats->written, stats->reused, tm.ElapsedSeconds(), root);
  }
  std::cout << absl::StrFormat("exported scene %d to %s/realsense in %.2f s; %s\n",
                               setup->scene.scene_id, scene_dir, scene_s, models_note);
  return 0;
}

// The NNN folders of ROOT/models, ascending.
std::vector<int> ModelIds(const std::string& root) {
  std::vector<int> ids;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(root + "/models", ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && name.size() == 3 &&
        std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      ids.push_back(std::stoi(name));
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

int CheckModelsCommand(const Args& args) {
  if (!args.Has("root")) return Fail("check-models", InvalidArgument("--root DIR is required"));
  const std::string root = args.GetString("root", "");
  std::vector<int> todo;
  if (args.Has("ids")) {
    auto ids = args.GetIntList("ids", {});
    if (!ids.ok()) return Fail("check-models", ids.status());
    todo = *std::move(ids);
  } else {
    todo = ModelIds(root);
  }
  if (todo.empty()) {
    return Fail("check-models", NotFound("no model folders NNN under ", root, "/models"));
  }
  int bad = 0;
  for (int id : todo) {
    auto check = sim::CheckGraspNetModel(root, id);
    if (!check.ok()) {
      std::cout << absl::StrFormat("model %03d: ERROR %s\n", id, check.status().ToString());
      ++bad;
      continue;
    }
    const geometry::SdfMeshCheck& s = check->sdf;
    std::cout << absl::StrFormat(
        "model %03d: ply %d v %d f, obj %d v %d f; sdf dx %.6g, %d/%d signs off, max near error "
        "%.3g m: %s\n",
        id, check->ply_vertices, check->ply_faces, check->obj_vertices, check->obj_faces, s.dx,
        s.sign_mismatches, s.sign_checked, s.max_near_error,
        check->problems.empty() ? "ok" : absl::StrJoin(check->problems, "; "));
    bad += !check->problems.empty();
  }
  std::cout << absl::StrFormat("%d of %d models ok\n", static_cast<int>(todo.size()) - bad,
                               todo.size());
  return bad == 0 ? 0 : 1;
}

}  // namespace

int RunSimCommand(int argc, char** argv) {
  const std::string sub = argc > 2 ? argv[2] : "";
  if (sub.empty() || sub == "--help" || sub == "help") {
    std::cout << kUsage;
    return sub.empty() ? 2 : 0;
  }
  if (sub != "scene" && sub != "views" && sub != "render" && sub != "export-graspnet" &&
      sub != "check-models") {
    std::cerr << "ngf sim: unknown subcommand '" << sub << "'\n" << kUsage;
    return 2;
  }
  const absl::StatusOr<Args> parsed = Args::Parse(argc, argv, 3, SubcommandFlags(sub));
  if (!parsed.ok()) return Fail(sub, parsed.status());
  const Args& args = *parsed;
  if (args.GetBool("help")) {
    std::cout << kUsage;
    return 0;
  }
  if (sub == "scene") return SceneCommand(args);
  if (sub == "views") return ViewsCommand(args);
  if (sub == "render") return RenderCommand(args);
  if (sub == "check-models") return CheckModelsCommand(args);
  return ExportCommand(args);
}

}  // namespace ngf::cli
