// `ngf bench observe`: one Scene::Observe on a simulated test-seen scene at
// the DESIGN defaults (phases A and B of 50 iterations, 1000 rays × 40
// samples, mesh refresh at 5 mm, Embree build), with the split by stage.
//
// Workload: scene 100 (10 objects), RealSense frames at 640×360 with noise,
// the start view 0 and a 10-step random walk on the 9–11 cm ring (seed 0), so
// the window grows 1 → 11 keyframes. The graspness target of each view is the
// object mask (1 on object pixels): the workload of phase B does not depend on
// the target's values, and this keeps label computation out of the benchmark
// (`ngf map` runs the same loop with the ground-truth model and reports
// quality). The first view (100 iterations per phase, ×5 learning rates) is
// reported apart; the headline is the median over the later views.
//
// Memory: the process's resident set (VmRSS) before the scene is created and
// after the last view (the idle scene), its peak (VmHWM, an upper bound on the
// scene's peak during Observe), and the scene's own accounting (planes, Adam
// moments upper bound, keyframes, mesh).
//
// Flags: --views N (later views, default 10; --quick 3), --downsample F,
// --backward-skip F (MapperConfig::geometry_backward_skip), --alpha eslam|spacing,
// --twin KEY=VALUE: a second scene with one setting changed observes every
// view just before or after the first, in turns (interleaved, so machine noise
// hits both alike)
// and the ratio of the two medians is reported (memory then counts both);
// KEY is backward-skip (a number), alpha (spacing|eslam), release-scratch
// (0|1) or early-termination (0|1).
// --isa all: one scene per kernel ISA the CPU has, observing every view in
// turns; each ISA's medians and their ratios (ngf/core/cpu.h).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/strings/numbers.h"
#include "ngf/bench/bench.h"
#include "ngf/core/cpu.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/scene/scene.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::bench {
namespace {

// The "<key> <n> kB" entry of a /proc file of this process, in bytes (0 if
// the file or the key is missing). Used for VmRSS / VmHWM (resident set and
// its peak, /proc/self/status) and AnonHugePages (/proc/self/smaps_rollup:
// memory on transparent huge pages; the field's large arrays ask for them
// with MADV_HUGEPAGE, the kernel grants them depending on fragmentation).
int64_t ProcBytes(const char* path, const char* key) {
  std::ifstream in(path);
  std::string word;
  while (in >> word) {
    if (word == key) {
      int64_t kb = 0;
      in >> kb;
      return kb * 1024;
    }
    std::getline(in, word);
  }
  return 0;
}

// `config` with the one setting of a --twin KEY=VALUE changed.
absl::StatusOr<scene::SceneConfig> TwinConfig(const scene::SceneConfig& config,
                                              const std::string& spec) {
  const size_t eq = spec.find('=');
  if (eq == std::string::npos) {
    return InvalidArgument("--twin must be KEY=VALUE, got '", spec, "'");
  }
  const std::string key = spec.substr(0, eq), value = spec.substr(eq + 1);
  scene::SceneConfig c = config;
  double x = 0;
  if (key == "backward-skip" && absl::SimpleAtod(value, &x)) {
    c.mapper.geometry_backward_skip = static_cast<float>(x);
  } else if (key == "alpha" && (value == "spacing" || value == "eslam")) {
    c.mapper.spacing_aware_alpha = value == "spacing";
  } else if (key == "release-scratch" && (value == "0" || value == "1")) {
    c.mapper.release_scratch = value == "1";
  } else if (key == "early-termination" && (value == "0" || value == "1")) {
    c.mapper.phase_b_early_termination = value == "1";
  } else {
    return InvalidArgument(
        "--twin: unknown setting or bad value '", spec,
        "' (backward-skip=F, alpha=spacing|eslam, release-scratch=0|1, early-termination=0|1)");
  }
  NGF_RETURN_IF_ERROR(c.Validate());
  return c;
}

// `ngf bench observe --isa all`: one scene per kernel ISA, all with the same config; every view
// is observed by each in turns (rotating which goes first), so the machine's drift hits them
// alike. One RESULT line per ISA (the later views' medians) and one with the ratios.
absl::Status CompareIsas(const std::vector<Isa>& isas, const scene::SceneConfig& config,
                         const std::vector<int>& views, const std::vector<RgbdFrame>& frames,
                         const std::vector<FloatImage>& targets, int threads, std::ostream& out) {
  struct PerIsa {
    std::unique_ptr<scene::Scene> scene;
    std::vector<double> total, phase_a, phase_b, mesh;
  };
  std::vector<PerIsa> runs(isas.size());
  for (PerIsa& r : runs) {
    NGF_ASSIGN_OR_RETURN(r.scene, scene::Scene::Create(config, nullptr));
  }
  const double speed_before = MachineSpeedIndex();
  for (size_t k = 0; k < frames.size(); ++k) {
    out << "  view " << views[k] << ":";
    for (size_t j = 0; j < isas.size(); ++j) {
      const size_t i = (j + k) % isas.size();
      const ScopedIsa scoped(isas[i]);
      NGF_RETURN_IF_ERROR(scoped.status());
      NGF_ASSIGN_OR_RETURN(const scene::SceneObserveStats s,
                           runs[i].scene->ObserveWithTarget(frames[k], targets[k]));
      out << " " << IsaName(isas[i]) << " " << Fixed(s.total_ms, 1) << " ms";
      if (k == 0) continue;  // the first view (100 iterations per phase) is not in the medians
      runs[i].total.push_back(s.total_ms);
      runs[i].phase_a.push_back(s.mapping.phase_a.seconds * 1e3);
      runs[i].phase_b.push_back(s.mapping.phase_b.seconds * 1e3);
      runs[i].mesh.push_back(s.mesh_ms);
    }
    out << "\n";
  }
  const double speed_after = MachineSpeedIndex();
  std::vector<std::pair<std::string, std::string>> ratios;
  for (size_t i = 0; i < isas.size(); ++i) {
    const PerIsa& r = runs[i];
    PrintResult(out, "observe",
                {{"isa", IsaName(isas[i])},
                 {"median_ms", Fixed(Median(r.total), 1)},
                 {"phase_a_ms", Fixed(Median(r.phase_a), 1)},
                 {"phase_b_ms", Fixed(Median(r.phase_b), 1)},
                 {"mesh_ms", Fixed(Median(r.mesh), 1)},
                 {"views", std::to_string(r.total.size())},
                 {"threads", std::to_string(threads)}});
    if (i == 0) continue;
    ratios.push_back({std::string(IsaName(isas[i])) + "_over_" + IsaName(isas[0]) + "_time",
                      Fixed(Median(r.total) / Median(runs[0].total), 3)});
  }
  ratios.push_back({"speed_index_before", Fixed(speed_before, 3)});
  ratios.push_back({"speed_index_after", Fixed(speed_after, 3)});
  ratios.push_back({"isa", "all"});
  PrintResult(out, "observe_isa_ratios", ratios);
  return absl::OkStatus();
}

}  // namespace

absl::Status RunObserveBench(const BenchOptions& options, std::ostream& out) {
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  NGF_ASSIGN_OR_RETURN(const int later, NumberFlag<int>(options, "views", options.quick ? 3 : 10));
  NGF_ASSIGN_OR_RETURN(const int downsample, NumberFlag<int>(options, "downsample", 2));
  if (later < 1) return InvalidArgument("--views must be >= 1, got ", later);

  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  NGF_ASSIGN_OR_RETURN(const sim::SimScene sim_scene, sim::GenerateScene(*library, 100, 0));
  NGF_ASSIGN_OR_RETURN(auto world, sim::SimWorld::Create(library, sim_scene));
  NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
  NGF_ASSIGN_OR_RETURN(const std::vector<int> views, space.RandomWalk(0, later, 0));
  sim::SensorConfig sc;
  NGF_ASSIGN_OR_RETURN(sc.intrinsics, CameraIntrinsics::RealSenseD435().Downsampled(downsample));
  const sim::RgbdSensor sensor(sc);
  std::vector<RgbdFrame> frames;
  std::vector<FloatImage> targets;
  for (int v : views) {
    NGF_ASSIGN_OR_RETURN(RgbdFrame f, sensor.Render(*world, space.pose(v), v));
    FloatImage g(f.depth_m.width(), f.depth_m.height(), 1, 0.0f);
    for (size_t i = 0; i < g.num_pixels(); ++i) g.data()[i] = f.label.data()[i] > 0 ? 1.0f : 0;
    frames.push_back(std::move(f));
    targets.push_back(std::move(g));
  }
  out << "observe: scene 100, " << views.size() << " views at " << sc.intrinsics.width << "x"
      << sc.intrinsics.height << ", " << threads << " threads\n";

  // Measured outside the memory window below (it allocates a small field of its own).
  const double speed_before = MachineSpeedIndex();
  const int64_t rss_before = ProcBytes("/proc/self/status", "VmRSS:");
  scene::SceneConfig config;
  config.mapper.num_slots = threads;
  NGF_ASSIGN_OR_RETURN(const double skip, NumberFlag<double>(options, "backward-skip",
                                                             config.mapper.geometry_backward_skip));
  config.mapper.geometry_backward_skip = static_cast<float>(skip);
  if (auto it = options.extra.find("alpha"); it != options.extra.end()) {
    if (it->second != "eslam" && it->second != "spacing") {
      return InvalidArgument("--alpha must be eslam or spacing, got '", it->second, "'");
    }
    config.mapper.spacing_aware_alpha = it->second == "spacing";
  }
  if (const std::vector<Isa> isas = IsasToCompare(options); !isas.empty()) {
    return CompareIsas(isas, config, views, frames, targets, threads, out);
  }
  NGF_ASSIGN_OR_RETURN(auto scene, scene::Scene::Create(config, nullptr));
  std::unique_ptr<scene::Scene> twin;
  std::string twin_spec;
  if (auto it = options.extra.find("twin"); it != options.extra.end()) {
    twin_spec = it->second;
    NGF_ASSIGN_OR_RETURN(const scene::SceneConfig tc, TwinConfig(config, twin_spec));
    NGF_ASSIGN_OR_RETURN(twin, scene::Scene::Create(tc, nullptr));
  }
  std::vector<double> twin_total, utilization, fold, a_field, a_adam, b_field, b_adam;
  std::vector<double> mc_coarse, mc_select, mc_fine, mc_march, mc_normals, mc_cells, mc_active;
  std::vector<double> total, phase_a, phase_b, mesh, embree, sampling, field, optimizer;
  std::vector<double> mc_ms, cull_ms, attr_ms, mc_evals, head_frac, backward_frac, b_geometry_frac;
  double first_total = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    // With a twin, the two scenes take turns going first, so a bias of the
    // second slot (caches, clocks) does not land on one of them.
    const bool twin_first = twin != nullptr && k % 2 == 1;
    auto observe_twin = [&]() -> absl::Status {
      if (twin == nullptr) return absl::OkStatus();
      NGF_ASSIGN_OR_RETURN(const scene::SceneObserveStats ts,
                           twin->ObserveWithTarget(frames[k], targets[k]));
      if (k > 0) twin_total.push_back(ts.total_ms);
      return absl::OkStatus();
    };
    if (twin_first) NGF_RETURN_IF_ERROR(observe_twin());
    const double cpu0 = ProcessCpuSeconds();
    NGF_ASSIGN_OR_RETURN(const scene::SceneObserveStats s,
                         scene->ObserveWithTarget(frames[k], targets[k]));
    const double cpu_s = ProcessCpuSeconds() - cpu0;
    if (!twin_first) NGF_RETURN_IF_ERROR(observe_twin());
    const mapping::PhaseStats& a = s.mapping.phase_a;
    const mapping::PhaseStats& b = s.mapping.phase_b;
    out << "  view " << views[k] << " (window " << s.mapping.window_size << "): total "
        << Fixed(s.total_ms, 1) << " ms = phase A " << Fixed(a.seconds * 1e3, 1) << " + phase B "
        << Fixed(b.seconds * 1e3, 1) << " + mesh " << Fixed(s.mesh_ms, 1) << " (" << s.mesh.faces
        << " tris) + embree " << Fixed(s.embree_ms, 1) << "\n";
    if (k == 0) {
      first_total = s.total_ms;
      continue;
    }
    total.push_back(s.total_ms);
    // Busy share of the cores while this Observe ran (1 = every core busy).
    utilization.push_back(cpu_s * 1e3 / (s.total_ms * threads));
    fold.push_back(s.mapping.fold_s * 1e3);
    phase_a.push_back(a.seconds * 1e3);
    phase_b.push_back(b.seconds * 1e3);
    mesh.push_back(s.mesh_ms);
    embree.push_back(s.embree_ms);
    sampling.push_back((a.sampling_s + b.sampling_s) * 1e3);
    field.push_back((a.field_s + b.field_s) * 1e3);
    optimizer.push_back((a.optimizer_s + b.optimizer_s) * 1e3);
    a_field.push_back(a.field_s * 1e3);
    a_adam.push_back(a.optimizer_s * 1e3);
    b_field.push_back(b.field_s * 1e3);
    b_adam.push_back(b.optimizer_s * 1e3);
    head_frac.push_back(static_cast<double>(a.head_samples + b.head_samples) /
                        std::max<int64_t>(1, a.samples + b.samples));
    backward_frac.push_back(static_cast<double>(a.backward_samples) /
                            std::max<int64_t>(1, a.samples));
    // Phase A evaluates the geometry at every sample; phase B skips the
    // samples past opacity (MapperConfig::phase_b_early_termination).
    b_geometry_frac.push_back(static_cast<double>(b.samples) / std::max<int64_t>(1, a.samples));
    mc_ms.push_back(s.mesh.mc_ms);
    cull_ms.push_back(s.mesh.cull_ms);
    attr_ms.push_back(s.mesh.attributes_ms);
    mc_evals.push_back(static_cast<double>(s.mesh.mc.field_evaluations));
    mc_coarse.push_back(s.mesh.mc.coarse_eval_ms);
    mc_select.push_back(s.mesh.mc.select_ms);
    mc_fine.push_back(s.mesh.mc.fine_eval_ms);
    mc_march.push_back(s.mesh.mc.mc_ms);
    mc_normals.push_back(s.mesh.mc.normals_ms);
    mc_cells.push_back(static_cast<double>(s.mesh.mc.fine_cells_visited));
    mc_active.push_back(static_cast<double>(s.mesh.mc.active_coarse_cells));
  }
  const int64_t rss_after = ProcBytes("/proc/self/status", "VmRSS:");
  const int64_t rss_peak = ProcBytes("/proc/self/status", "VmHWM:");
  const int64_t huge = ProcBytes("/proc/self/smaps_rollup", "AnonHugePages:");
  const scene::SceneMemory mem = scene->memory();
  // After the memory readings: rendering the trained field (what evaluation
  // and view planning run), the first view's camera at half the frame size
  // (320x180 from 640x360).
  std::vector<double> render_ms;
  for (int r = 0; r < 3; ++r) {
    Timer t;
    NGF_ASSIGN_OR_RETURN(const mapping::RenderedView rv,
                         scene->Render(frames[0].intrinsics, frames[0].T_W_C, 2));
    render_ms.push_back(t.ElapsedMs());
    (void)rv;
  }
  const double speed_after = MachineSpeedIndex();
  PrintResult(out, "observe",
              {{"median_ms", Fixed(Median(total), 1)},
               {"phase_a_ms", Fixed(Median(phase_a), 1)},
               {"phase_b_ms", Fixed(Median(phase_b), 1)},
               {"mesh_ms", Fixed(Median(mesh), 1)},
               {"embree_ms", Fixed(Median(embree), 1)},
               {"first_view_ms", Fixed(first_total, 1)},
               {"views", std::to_string(total.size())},
               {"threads", std::to_string(threads)},
               {"render_ms", Fixed(Median(render_ms), 1)},
               {"speed_index_before", Fixed(speed_before, 3)},
               {"speed_index_after", Fixed(speed_after, 3)}});
  if (twin != nullptr) {
    PrintResult(out, "observe_twin",
                {{"median_ms", Fixed(Median(total), 1)},
                 {"twin_median_ms", Fixed(Median(twin_total), 1)},
                 {"ratio_twin_over_this", Fixed(Median(twin_total) / Median(total), 3)},
                 {"twin", twin_spec}});
  }
  PrintResult(out, "observe_stages",
              {{"sampling_ms", Fixed(Median(sampling), 1)},
               {"field_fwd_bwd_ms", Fixed(Median(field), 1)},
               {"reduce_adam_ms", Fixed(Median(optimizer), 1)},
               {"phase_a_field_ms", Fixed(Median(a_field), 1)},
               {"phase_a_adam_ms", Fixed(Median(a_adam), 1)},
               {"phase_b_field_ms", Fixed(Median(b_field), 1)},
               {"phase_b_adam_ms", Fixed(Median(b_adam), 1)},
               {"head_sample_fraction", Fixed(Median(head_frac), 3)},
               {"phase_a_backward_fraction", Fixed(Median(backward_frac), 3)},
               {"phase_b_geometry_fraction", Fixed(Median(b_geometry_frac), 3)},
               {"fold_ms", Fixed(Median(fold), 2)},
               {"mesh_ms", Fixed(Median(mesh), 1)},
               {"embree_ms", Fixed(Median(embree), 1)},
               {"cpu_utilization", Fixed(Median(utilization), 3)}});
  PrintResult(out, "observe_mesh",
              {{"marching_cubes_ms", Fixed(Median(mc_ms), 1)},
               {"cull_ms", Fixed(Median(cull_ms), 1)},
               {"vertex_attributes_ms", Fixed(Median(attr_ms), 1)},
               {"tsdf_evaluations", Fixed(Median(mc_evals), 0)},
               {"mc_coarse_eval_ms", Fixed(Median(mc_coarse), 1)},
               {"mc_select_ms", Fixed(Median(mc_select), 1)},
               {"mc_fine_eval_ms", Fixed(Median(mc_fine), 1)},
               {"mc_march_ms", Fixed(Median(mc_march), 1)},
               {"mc_normals_ms", Fixed(Median(mc_normals), 1)},
               {"mc_active_coarse_cells", Fixed(Median(mc_active), 0)},
               {"mc_fine_cells_visited", Fixed(Median(mc_cells), 0)}});
  PrintResult(out, "observe_memory",
              {{"rss_delta_mb", Fixed((rss_after - rss_before) / 1e6, 1)},
               {"rss_mb", Fixed(rss_after / 1e6, 1)},
               {"peak_rss_delta_mb", Fixed((rss_peak - rss_before) / 1e6, 1)},
               {"anon_huge_mb", Fixed(huge / 1e6, 1)},
               {"planes_mb", Fixed(mem.planes / 1e6, 1)},
               {"adam_max_mb", Fixed(mem.adam / 1e6, 1)},
               {"keyframes_mb", Fixed(mem.keyframes / 1e6, 1)},
               {"mesh_mb", Fixed(mem.mesh / 1e6, 1)},
               {"folded_mb", Fixed(mem.folded / 1e6, 1)},
               {"keyframes", std::to_string(scene->num_views())}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
