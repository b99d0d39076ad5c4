#include "ngf/cli/map_setup.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/grasp/gripper.h"
#include "ngf/graspness/geometric_model.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"
#include "ngf/io/ply.h"
#include "ngf/sim/ground_truth_model.h"

namespace ngf::cli {

// Upper bounds keep one flag from asking for unbounded work or memory (a batch of rays costs
// ≈ 2.4 KB per ray over the 10 iterations drawn together; a task slot ≈ 10 MB).
constexpr int64_t kMaxIterations = 100000;
constexpr int64_t kMaxRays = 100000;
constexpr int64_t kMaxWalkSteps = 10000;

FlagSpecs MapFlags() {
  return MergeFlags({SensorFlags(),
                     {{"views", IntListFlag(0, 255, 256)},
                      {"all", BoolFlag()},
                      {"walk", StringFlag()},
                      {"even", IntFlag(1, 256)},
                      {"walk-seed", IntFlag(0, kMaxFlagInteger)},
                      {"graspness", StringFlag()},
                      {"graspness-model", StringFlag()},
                      {"graspness-runtime", StringFlag()},
                      {"cache", StringFlag()},
                      {"iterations-first", IntFlag(0, kMaxIterations)},
                      {"iterations", IntFlag(0, kMaxIterations)},
                      {"rays", IntFlag(1, kMaxRays)},
                      {"stratified", IntFlag(2, 127)},
                      {"surface", IntFlag(0, 126)},
                      {"beta-init", NumberFlag(1e-3, 1e3)},
                      {"mapper-seed", IntFlag(0, kMaxFlagInteger)},
                      {"threads", IntFlag(0, 256)},
                      {"voxel", NumberFlag(1e-3, 0.1)},
                      {"rendered-graspness", BoolFlag()},
                      {"no-eval", BoolFlag()},
                      {"eval-downsample", IntFlag(1, 64)},
                      {"alpha", StringFlag()},
                      {"backward-skip", NumberFlag(0, 0.999)},
                      {"sdf-center", NumberFlag(0, 1e9)},
                      {"sdf-tail", NumberFlag(0, 1e9)},
                      {"free-space", NumberFlag(0, 1e9)}}});
}

absl::StatusOr<std::vector<int>> MapViewsFromArgs(const Args& args,
                                                  const sim::PerceptionSpace& space,
                                                  std::pair<int, int> fallback_walk) {
  const int given = args.Has("views") + args.GetBool("all") + args.Has("walk") + args.Has("even");
  if (given > 1) return InvalidArgument("give only one of --views, --all, --even and --walk");
  if (args.Has("even")) {
    NGF_ASSIGN_OR_RETURN(const int64_t n, args.GetInt("even", 0));
    if (n > space.size()) {
      return InvalidArgument("--even must be in [1, ", space.size(), "], got ", n);
    }
    std::vector<int> v;
    for (int64_t i = 0; i < n; ++i) v.push_back(static_cast<int>(i * space.size() / n));
    return v;
  }
  if (args.Has("views")) {
    NGF_ASSIGN_OR_RETURN(std::vector<int> v, args.GetIntList("views", {}));
    for (int i : v) NGF_RETURN_IF_ERROR(Annotate(space.Pose(i).status(), "--views"));
    if (v.empty()) return InvalidArgument("--views is empty");
    return v;
  }
  if (args.GetBool("all")) {
    std::vector<int> v(space.size());
    for (int i = 0; i < space.size(); ++i) v[i] = i;
    return v;
  }
  std::pair<int, int> walk = fallback_walk;
  if (args.Has("walk")) {
    const std::string w = args.GetString("walk", "");
    const std::vector<std::string> parts = absl::StrSplit(w, ':');
    if (parts.size() != 2 || !absl::SimpleAtoi(parts[0], &walk.first) ||
        !absl::SimpleAtoi(parts[1], &walk.second)) {
      return InvalidArgument("--walk must be START:STEPS, got '", w, "'");
    }
    if (walk.first < 0 || walk.first >= space.size() || walk.second < 0 ||
        walk.second > kMaxWalkSteps) {
      return InvalidArgument("--walk=", w, ": START must be in [0, ", space.size() - 1,
                             "] and STEPS in [0, ", kMaxWalkSteps, "]");
    }
  }
  NGF_ASSIGN_OR_RETURN(const int64_t seed, args.GetInt("walk-seed", 0));
  auto v = space.RandomWalk(walk.first, walk.second, static_cast<uint64_t>(seed));
  if (!v.ok()) return Annotate(v.status(), "--walk");
  return v;
}

absl::StatusOr<MapInputs> MapInputsFromArgs(const Args& args, std::pair<int, int> fallback_walk) {
  MapInputs in;
  NGF_ASSIGN_OR_RETURN(in.setup, SetUpScene(args));
  NGF_ASSIGN_OR_RETURN(in.space, sim::PerceptionSpace::Create());
  NGF_ASSIGN_OR_RETURN(in.views, MapViewsFromArgs(args, in.space, fallback_walk));
  return in;
}

namespace {

// InvalidArgument for the ONNX model's flags with another --graspness.
absl::Status CheckOnnxOnlyFlags(const Args& args, const std::string& kind) {
  for (const char* flag : {"graspness-model", "graspness-runtime"}) {
    if (kind != "onnx" && args.Has(flag)) {
      return InvalidArgument("--", flag, " is for --graspness onnx, not for '", kind, "'");
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<GraspnessSetup> GraspnessFromArgs(const Args& args, const sim::SimWorld& world) {
  const std::string kind = args.GetString("graspness", "onnx");
  NGF_RETURN_IF_ERROR(CheckOnnxOnlyFlags(args, kind));
  GraspnessSetup g;
  if (kind == "none") return g;
  if (kind != "gt" && kind != "geometric" && kind != "onnx") {
    return InvalidArgument("--graspness must be onnx, gt, geometric or none, got '", kind, "'");
  }
  // The truth is the gt model's targets, and what the rendered graspness of any model is
  // scored against (not needed for geometric with --no-eval).
  if (kind == "gt" || !args.GetBool("no-eval")) {
    sim::GroundTruthConfig cfg;
    cfg.cache_dir = args.GetString("cache", sim::DefaultCacheDir());
    NGF_ASSIGN_OR_RETURN(g.ground_truth, sim::SceneGroundTruth::Build(world, cfg));
  }
  if (kind == "gt") {
    g.model = std::make_shared<sim::GroundTruthGraspnessModel>(g.ground_truth);
  } else {
    NGF_ASSIGN_OR_RETURN(g.model, GraspnessModelFromArgs(args));
  }
  return g;
}

absl::StatusOr<std::shared_ptr<const graspness::GraspnessModel>> GraspnessModelFromArgs(
    const Args& args) {
  const std::string kind = args.GetString("graspness", "onnx");
  NGF_RETURN_IF_ERROR(CheckOnnxOnlyFlags(args, kind));
  std::shared_ptr<const graspness::GraspnessModel> model;
  if (kind == "onnx") {
    graspness::OnnxGraspnessConfig config;
    const std::string runtime = args.GetString("graspness-runtime", "auto");
    if (runtime != "auto" && runtime != "opencv") {
      return InvalidArgument("--graspness-runtime must be auto or opencv, got '", runtime, "'");
    }
    if (runtime == "opencv") config.runtime = graspness::GraspnessRuntime::kOpenCv;
    NGF_ASSIGN_OR_RETURN(
        model,
        graspness::OnnxGraspnessModel::Load(
            args.GetString("graspness-model", graspness::DefaultGraspnessModelPath()), config));
  } else if (kind == "geometric") {
    NGF_ASSIGN_OR_RETURN(model, graspness::GeometricGraspnessModel::Create());
  } else if (kind != "none") {
    return InvalidArgument("--graspness must be onnx, geometric or none without a simulated scene",
                           " (gt needs the simulator's labels), got '", kind, "'");
  }
  return model;
}

absl::StatusOr<scene::SceneConfig> SceneConfigFromArgs(const Args& args) {
  scene::SceneConfig c;
  mapping::MapperConfig& m = c.mapper;
  NGF_ASSIGN_OR_RETURN(const int64_t first,
                       args.GetInt("iterations-first", m.first_view_iterations));
  NGF_ASSIGN_OR_RETURN(const int64_t iters, args.GetInt("iterations", m.iterations_per_phase));
  NGF_ASSIGN_OR_RETURN(const int64_t rays, args.GetInt("rays", m.rays_per_iteration));
  NGF_ASSIGN_OR_RETURN(const int64_t seed, args.GetInt("mapper-seed", 0));
  NGF_ASSIGN_OR_RETURN(const int64_t threads, args.GetInt("threads", 0));
  NGF_ASSIGN_OR_RETURN(const double voxel, args.GetDouble("voxel", c.mesh.voxel_size_m));
  NGF_ASSIGN_OR_RETURN(const int64_t strat, args.GetInt("stratified", m.n_stratified));
  NGF_ASSIGN_OR_RETURN(const int64_t surf, args.GetInt("surface", m.n_surface));
  NGF_ASSIGN_OR_RETURN(const double beta, args.GetDouble("beta-init", m.field.beta_init));
  m.field.beta_init = static_cast<float>(beta);
  const std::string alpha = args.GetString("alpha", m.spacing_aware_alpha ? "spacing" : "eslam");
  if (alpha != "eslam" && alpha != "spacing") {
    return InvalidArgument("--alpha must be eslam or spacing, got '", alpha, "'");
  }
  m.spacing_aware_alpha = alpha == "spacing";
  NGF_ASSIGN_OR_RETURN(const double skip,
                       args.GetDouble("backward-skip", m.geometry_backward_skip));
  m.geometry_backward_skip = static_cast<float>(skip);
  NGF_ASSIGN_OR_RETURN(const double w_center, args.GetDouble("sdf-center", m.weights.sdf_center));
  NGF_ASSIGN_OR_RETURN(const double w_tail, args.GetDouble("sdf-tail", m.weights.sdf_tail));
  NGF_ASSIGN_OR_RETURN(const double w_fs, args.GetDouble("free-space", m.weights.free_space));
  m.weights.sdf_center = static_cast<float>(w_center);
  m.weights.sdf_tail = static_cast<float>(w_tail);
  m.weights.free_space = static_cast<float>(w_fs);
  m.n_stratified = static_cast<int>(strat);
  m.n_surface = static_cast<int>(surf);
  m.first_view_iterations = static_cast<int>(first);
  m.iterations_per_phase = static_cast<int>(iters);
  m.rays_per_iteration = static_cast<int>(rays);
  m.seed = static_cast<uint64_t>(seed);
  m.num_slots = static_cast<int>(threads);
  c.mesh.voxel_size_m = static_cast<float>(voxel);
  NGF_RETURN_IF_ERROR(c.Validate());
  c.graspness_on_rendered_depth = args.GetBool("rendered-graspness");
  return c;
}

void PrintObserveLine(std::ostream& out, int step, int view, const scene::SceneObserveStats& s) {
  out << absl::StrFormat(
      "  step %3d view %3d: window %2d | graspness %6.1f ms | phase A %4d it %7.1f ms loss "
      "%.4f→%.4f | phase B %4d it %7.1f ms | mesh %5.1f ms (%d tris) | embree %4.1f ms | total "
      "%7.1f ms\n",
      step, view, s.mapping.window_size, s.graspness_ms, s.mapping.phase_a.iterations,
      s.mapping.phase_a.seconds * 1e3, s.mapping.phase_a.first_loss, s.mapping.phase_a.last_loss,
      s.mapping.phase_b.iterations, s.mapping.phase_b.seconds * 1e3, s.mesh_ms, s.mesh.faces,
      s.embree_ms, s.total_ms);
  if (!s.mapping.target_error.empty()) {
    out << "  step " << step << ": no graspness target (" << s.mapping.target_error << ")\n";
  }
}

void PrintQuality(std::ostream& out, const scene::SimMappingResult& r) {
  const eval::ViewQuality& q = r.views;
  out << absl::StrFormat(
      "  rendered depth L1 on object pixels: %.2f mm (bias %+.2f mm; TSDF zero crossing %.2f mm, "
      "%d pixels); interior object pixels %.2f mm (bias %+.2f mm; zero crossing %.2f mm, %d "
      "pixels)\n",
      q.depth_l1_m() * 1e3, q.depth_bias_m() * 1e3, q.surface_l1_m() * 1e3, q.object_pixels,
      q.interior_l1_m() * 1e3, q.interior_bias_m() * 1e3, q.interior_surface_l1_m() * 1e3,
      q.interior_pixels);
  if (q.grasp_pixels > 0) {
    out << absl::StrFormat(
        "  rendered graspness MAE: %.4f (constant predictor %.4f, ratio %.2f) over %d pixels\n",
        q.graspness_mae(), q.constant_mae(),
        q.constant_mae() > 0 ? q.graspness_mae() / q.constant_mae() : 0.0, q.grasp_pixels);
  }
  if (r.mesh) {
    out << absl::StrFormat(
        "  mesh accuracy %.2f mm (%.1f%% within 5 mm), completion %.2f mm (%.1f%% within 5 mm); "
        "completion of the surface the views saw %.2f mm (%.1f%% within 5 mm, %.0f%% of the "
        "samples)\n",
        r.mesh->accuracy_mean_m * 1e3, 100 * r.mesh->accuracy_ratio_5mm,
        r.mesh->completion_mean_m * 1e3, 100 * r.mesh->completion_ratio_5mm,
        r.mesh->visible_completion_mean_m * 1e3, 100 * r.mesh->visible_completion_ratio_5mm,
        r.mesh->samples ? 100.0 * r.mesh->visible_samples / r.mesh->samples : 0.0);
    out << absl::StrFormat(
        "  completion of the object surface not resting on the table %.2f mm (%.1f%% within 5 "
        "mm, %.0f%% of the samples)\n",
        r.mesh->free_completion_mean_m * 1e3, 100 * r.mesh->free_completion_ratio_5mm,
        r.mesh->samples ? 100.0 * r.mesh->free_samples / r.mesh->samples : 0.0);
    out << absl::StrFormat(
        "  accuracy of the mesh surface the views see %.2f mm (%.1f%% within 5 mm, %.0f%% of the "
        "samples)\n",
        r.mesh->visible_accuracy_mean_m * 1e3, 100 * r.mesh->visible_accuracy_ratio_5mm,
        r.mesh->samples ? 100.0 * r.mesh->visible_accuracy_samples / r.mesh->samples : 0.0);
  }
}

absl::Status WriteMappingOutputs(const std::string& dir, const scene::Scene& scene,
                                 const std::vector<int>& views,
                                 const scene::SimMappingResult& result) {
  NGF_RETURN_IF_ERROR(Annotate(io::EnsureDirectory(dir), "--out"));
  NGF_RETURN_IF_ERROR(
      scene.ExportMeshPly(dir + "/mesh_graspness.ply", scene::MeshColoring::kGraspness));
  NGF_RETURN_IF_ERROR(scene.ExportMeshPly(dir + "/mesh_rgb.ply", scene::MeshColoring::kAppearance));
  for (size_t i = 0; i < result.renders.size() && i < views.size(); ++i) {
    const mapping::RenderedView& r = result.renders[i];
    const std::string stem = absl::StrFormat("%s/view_%04d", dir, views[i]);
    NGF_RETURN_IF_ERROR(io::WriteDepthPng(stem + "_depth.png", r.depth_m));
    ColorImage rgb(r.rgb.width(), r.rgb.height(), 3, 0);
    for (size_t k = 0; k < rgb.vector().size(); ++k) {
      rgb.data()[k] = static_cast<uint8_t>(std::clamp(r.rgb.data()[k], 0.0f, 1.0f) * 255.0f + 0.5f);
    }
    NGF_RETURN_IF_ERROR(io::WriteColorPng(stem + "_rgb.png", rgb));
    NGF_RETURN_IF_ERROR(
        io::WriteFloatColormapPng(stem + "_graspness.png", r.graspness, 0.0f, 1.0f));
    if (i < result.truths.size()) {
      // Signed rendered − true depth on object pixels, −2 cm (blue) … +2 cm (red); black elsewhere.
      const RgbdFrame& truth = result.truths[i];
      FloatImage err(r.depth_m.width(), r.depth_m.height(), 1, std::nanf(""));
      for (size_t k = 0; k < err.num_pixels(); ++k) {
        if (truth.label.data()[k] > 0 && truth.depth_m.data()[k] > 0) {
          err.data()[k] = r.depth_m.data()[k] - truth.depth_m.data()[k];
        }
      }
      NGF_RETURN_IF_ERROR(io::WriteFloatColormapPng(stem + "_depth_error.png", err, -0.02f, 0.02f));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<MappingSession> RunMapping(const std::string& command, const Args& args,
                                          const MapInputs& in, std::ostream& out) {
  const SimSetup& setup = in.setup;
  const std::vector<int>& views = in.views;
  MappingSession m;
  NGF_ASSIGN_OR_RETURN(m.sensor, SensorConfigFromArgs(args, /*default_downsample=*/2));
  NGF_ASSIGN_OR_RETURN(const scene::SceneConfig config, SceneConfigFromArgs(args));
  NGF_ASSIGN_OR_RETURN(const int64_t eval_ds, args.GetInt("eval-downsample", 4));
  Timer gt_timer;
  NGF_ASSIGN_OR_RETURN(m.grasp, GraspnessFromArgs(args, *setup.world));
  out << absl::StrFormat(
      "ngf %s: scene %d, %d objects, %d views, graspness %s (%.1f s), sensor %dx%d%s\n", command,
      setup.scene.scene_id, setup.scene.objects.size(), views.size(),
      m.grasp.model ? m.grasp.model->name() : "none", gt_timer.ElapsedSeconds(),
      m.sensor.intrinsics.width, m.sensor.intrinsics.height, m.sensor.noise ? " with noise" : "");
  NGF_ASSIGN_OR_RETURN(m.scene, scene::Scene::Create(config, m.grasp.model));
  scene::SimMappingOptions opt;
  opt.sensor = m.sensor;
  opt.evaluate = !args.GetBool("no-eval");
  opt.eval_downsample = static_cast<int>(eval_ds);
  opt.on_view = [&out](int step, int view, const scene::SceneObserveStats& s) {
    PrintObserveLine(out, step, view, s);
    out.flush();
  };
  NGF_ASSIGN_OR_RETURN(
      m.result, scene::MapSimViews(*setup.world, in.space, views, m.grasp.ground_truth.get(), opt,
                                   m.scene.get()));
  out << absl::StrFormat("ngf %s: mapped %d views in %.2f s (%.3f s per view)\n", command,
                         views.size(), m.result.map_s, m.result.map_s / views.size());
  if (opt.evaluate) PrintQuality(out, m.result);
  return m;
}

absl::Status WriteGraspsPly(const std::string& path, const scene::Scene& scene,
                            const grasp::GraspGroup& grasps_W, size_t max_grippers) {
  TriangleMesh plain = scene.ExportMesh(scene::MeshColoring::kAppearance);
  plain.vertex_scalars.clear();
  plain.normals.clear();
  if (!plain.has_colors()) plain.colors.assign(plain.num_vertices(), Rgb8{180, 180, 180});
  grasp::GripperMeshOptions options;
  options.color = Rgb8{40, 200, 60};
  const TriangleMesh grippers = grasp::GripperMeshes(grasps_W, max_grippers, options);
  return io::WritePly(path, geometry::Merge({&plain, &grippers}));
}

}  // namespace ngf::cli
