// `ngf bench plan` (issue 13): the latency of Scene::PlanNext with the graspness-inconsistency
// policy. Workload: simulated test-seen scene 100 mapped from view 0 and a ring walk (seed 0;
// 3 steps, --quick 1) at 640×360 with the shipped ONNX graspness model; then --candidates N
// (default 16) spherical-cap candidates 10 cm from the last view, each rendered from the field
// at 1/8 of the D435's 1280×720 (160×90) by the near-surface render (rays cast on the mesh,
// --front F (12) samples in front of each hit and --band B (16) around it), by the full render
// (Mapper::Render, the training sampling), by the dense reference (the released code's mesh-free
// 64 uniform, then 64 + 8 samples) and by the surface-hit render (the mesh hit refined on the
// field), the ONNX model on the rendered depth, the inconsistency gain; the renders in turns
// --repeats times (default 7), medians by stage, the speed-ups and Spearman's rho between the
// near-surface ranking and the full and dense ones, and between the surface-hit and the dense
// ones; the near-surface render once more with the network at the render's 160×90
// (model_upsample 1, the paper's 1/8 throughout; the default gives it 320×180). Then one PlanNext
// per policy on the same candidates (the baselines' latency). Last, near-surface against dense on
// 64 views spread over the whole perception space, whose gains differ more than those of 16
// neighbouring cap poses (the surface-hit render against dense there too).
#include <ostream>
#include <vector>

#include "absl/strings/str_format.h"
#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/planning/candidates.h"
#include "ngf/planning/ranking.h"
#include "ngf/scene/scene.h"
#include "ngf/scene/sim_mapping.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::bench {

absl::Status RunPlanBench(const BenchOptions& options, std::ostream& out) {
  NGF_ASSIGN_OR_RETURN(const int repeats,
                       NumberFlag<int>(options, "repeats", options.quick ? 3 : 7, 1, 1000));
  NGF_ASSIGN_OR_RETURN(const int count, NumberFlag<int>(options, "candidates", 16, 1, 4096));
  const scene::PlanOptions defaults;
  NGF_ASSIGN_OR_RETURN(const int band,
                       NumberFlag<int>(options, "band", defaults.band_samples, 2, 62));
  NGF_ASSIGN_OR_RETURN(const int front,
                       NumberFlag<int>(options, "front", defaults.front_samples, 0, 62));
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  NGF_ASSIGN_OR_RETURN(const sim::SimScene sim_scene, sim::GenerateScene(*library, 100, 0));
  NGF_ASSIGN_OR_RETURN(auto world, sim::SimWorld::Create(library, sim_scene));
  NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
  NGF_ASSIGN_OR_RETURN(const std::vector<int> walk,
                       space.RandomWalk(0, options.quick ? 1 : 3, /*seed=*/0));
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const graspness::GraspnessModel> model,
                       graspness::OnnxGraspnessModel::Load(graspness::DefaultGraspnessModelPath()));
  NGF_ASSIGN_OR_RETURN(auto scene, scene::Scene::Create(scene::SceneConfig{}, model));
  Timer setup;
  scene::SimMappingOptions map_options;
  NGF_ASSIGN_OR_RETURN(map_options.sensor.intrinsics, map_options.sensor.intrinsics.Downsampled(2));
  map_options.evaluate = false;
  NGF_RETURN_IF_ERROR(
      scene::MapSimViews(*world, space, walk, nullptr, map_options, scene.get()).status());
  out << absl::StrFormat("plan: scene 100 mapped from %d views in %.1f s; mesh %d triangles\n",
                         walk.size(), setup.ElapsedSeconds(), scene->mesh()->num_faces());

  const SE3 current = space.pose(walk.back());
  NGF_ASSIGN_OR_RETURN(const std::vector<planning::CandidateView> candidates,
                       planning::CapCandidates(current, {.count = count}));
  const CameraIntrinsics K = CameraIntrinsics::RealSenseD435();
  // The renders in turns, `repeats` times each; medians. The fourth is the near-surface render
  // with the network at the render's own 160×90 (model_upsample 1), the fifth the surface-hit
  // render (the mesh hit refined on the field, no volume rendering).
  constexpr int kRuns = 5;
  struct Runs {
    std::vector<double> total, render, model;
    scene::PlanResult last;
  } runs[kRuns];
  const scene::PlanRender renders[kRuns] = {
      scene::PlanRender::kNearSurface, scene::PlanRender::kFull, scene::PlanRender::kDense,
      scene::PlanRender::kNearSurface, scene::PlanRender::kSurface};
  for (int r = 0; r < repeats; ++r) {
    for (int k = 0; k < kRuns; ++k) {
      scene::PlanOptions o;
      o.render = renders[k];
      if (k == 3) o.model_upsample = 1;
      o.band_samples = band;
      o.front_samples = front;
      NGF_ASSIGN_OR_RETURN(runs[k].last, scene->PlanNext(K, candidates, o));
      runs[k].total.push_back(runs[k].last.total_ms);
      runs[k].render.push_back(runs[k].last.render_ms);
      runs[k].model.push_back(runs[k].last.model_ms);
    }
  }
  const char* names[kRuns] = {"near-surface", "full", "dense (reference)",
                              "near-surface, network at 160x90", "surface"};
  std::vector<double> gains[kRuns];
  for (int k = 0; k < kRuns; ++k) {
    for (const scene::ScoredCandidate& c : runs[k].last.candidates) gains[k].push_back(c.gain);
  }
  for (int k : {0, 1, 2, 4}) {
    out << "plan: gains (" << names[k] << "):";
    for (double g : gains[k]) out << absl::StrFormat(" %.4f", g);
    out << "\n";
  }
  NGF_ASSIGN_OR_RETURN(const double rho, planning::SpearmanRho(gains[0], gains[1]));
  NGF_ASSIGN_OR_RETURN(const double rho_dense, planning::SpearmanRho(gains[0], gains[2]));
  NGF_ASSIGN_OR_RETURN(const double rho_surface_dense, planning::SpearmanRho(gains[4], gains[2]));
  for (int k = 0; k < kRuns; ++k) {
    out << absl::StrFormat(
        "plan: %s render, %d candidates at 160x90: %.1f ms median total (render %.1f, model "
        "%.1f), %.2f ms per candidate; chose %d\n",
        names[k], candidates.size(), Median(runs[k].total), Median(runs[k].render),
        Median(runs[k].model), Median(runs[k].total) / candidates.size(), runs[k].last.choice);
  }
  out << absl::StrFormat(
      "plan: near-surface against full: render speed-up %.2fx (total %.2fx), Spearman rho %.3f\n",
      Median(runs[1].render) / Median(runs[0].render),
      Median(runs[1].total) / Median(runs[0].total), rho);
  out << absl::StrFormat(
      "plan: near-surface against dense: render speed-up %.2fx (total %.2fx), Spearman rho "
      "%.3f\n",
      Median(runs[2].render) / Median(runs[0].render),
      Median(runs[2].total) / Median(runs[0].total), rho_dense);
  out << absl::StrFormat(
      "plan: surface against dense: render speed-up %.2fx (total %.2fx), Spearman rho %.3f\n",
      Median(runs[2].render) / Median(runs[4].render),
      Median(runs[2].total) / Median(runs[4].total), rho_surface_dense);
  // The ranking over candidates with more contrast: 64 views spread over the whole perception
  // space (every fourth), seen and unseen sides, near-surface against dense, once.
  std::vector<planning::CandidateView> spread;
  for (int v = 0; v < space.size(); v += 4) spread.push_back({space.pose(v), v});
  scene::PlanOptions fast_options, dense_options;
  fast_options.band_samples = band;
  fast_options.front_samples = front;
  dense_options.render = scene::PlanRender::kDense;
  NGF_ASSIGN_OR_RETURN(const scene::PlanResult spread_fast,
                       scene->PlanNext(K, spread, fast_options));
  NGF_ASSIGN_OR_RETURN(const scene::PlanResult spread_dense,
                       scene->PlanNext(K, spread, dense_options));
  scene::PlanOptions surface_options;
  surface_options.render = scene::PlanRender::kSurface;
  NGF_ASSIGN_OR_RETURN(const scene::PlanResult spread_surface,
                       scene->PlanNext(K, spread, surface_options));
  std::vector<double> spread_gains[3];
  for (const auto& c : spread_fast.candidates) spread_gains[0].push_back(c.gain);
  for (const auto& c : spread_dense.candidates) spread_gains[1].push_back(c.gain);
  for (const auto& c : spread_surface.candidates) spread_gains[2].push_back(c.gain);
  NGF_ASSIGN_OR_RETURN(const double rho_spread,
                       planning::SpearmanRho(spread_gains[0], spread_gains[1]));
  NGF_ASSIGN_OR_RETURN(const double rho_spread_surface,
                       planning::SpearmanRho(spread_gains[2], spread_gains[1]));
  out << absl::StrFormat(
      "plan: %d views over the perception space: near-surface %.1f ms, dense %.1f ms (render "
      "speed-up %.2fx), Spearman rho %.3f, choices %d / %d\n",
      spread.size(), spread_fast.total_ms, spread_dense.total_ms,
      spread_dense.render_ms / spread_fast.render_ms, rho_spread, spread_fast.choice,
      spread_dense.choice);
  out << absl::StrFormat(
      "plan: %d views over the perception space: surface %.1f ms (render speed-up %.2fx "
      "against dense), Spearman rho %.3f, choice %d\n",
      spread.size(), spread_surface.total_ms, spread_dense.render_ms / spread_surface.render_ms,
      rho_spread_surface, spread_surface.choice);
  for (scene::PlanPolicy policy : scene::kAllPlanPolicies) {
    scene::PlanOptions o;
    o.policy = policy;
    NGF_ASSIGN_OR_RETURN(const scene::PlanResult p, scene->PlanNext(K, candidates, o));
    PrintResult(out, "plan-policy",
                {{"policy", scene::PlanPolicyName(policy)},
                 {"candidates", std::to_string(candidates.size())},
                 {"total_ms", Fixed(p.total_ms, 1)},
                 {"prepare_ms", Fixed(p.prepare_ms, 1)},
                 {"score_ms", Fixed(p.render_ms + p.model_ms, 1)},
                 {"choice", std::to_string(p.choice)}});
  }
  PrintResult(out, "plan",
              {{"candidates", std::to_string(candidates.size())},
               {"total_ms", Fixed(Median(runs[0].total), 1)},
               {"render_ms", Fixed(Median(runs[0].render), 1)},
               {"model_ms", Fixed(Median(runs[0].model), 1)},
               {"full_total_ms", Fixed(Median(runs[1].total), 1)},
               {"full_render_ms", Fixed(Median(runs[1].render), 1)},
               {"spearman_rho", Fixed(rho, 3)},
               {"dense_total_ms", Fixed(Median(runs[2].total), 1)},
               {"dense_render_ms", Fixed(Median(runs[2].render), 1)},
               {"dense_speedup", Fixed(Median(runs[2].total) / Median(runs[0].total), 2)},
               {"dense_spearman_rho", Fixed(rho_dense, 3)},
               {"spread_views", std::to_string(spread.size())},
               {"spread_dense_spearman_rho", Fixed(rho_spread, 3)},
               {"native_net_total_ms", Fixed(Median(runs[3].total), 1)},
               {"native_net_model_ms", Fixed(Median(runs[3].model), 1)},
               {"surface_total_ms", Fixed(Median(runs[4].total), 1)},
               {"surface_render_ms", Fixed(Median(runs[4].render), 1)},
               {"surface_dense_speedup", Fixed(Median(runs[2].total) / Median(runs[4].total), 2)},
               {"surface_dense_spearman_rho", Fixed(rho_surface_dense, 3)},
               {"spread_surface_dense_spearman_rho", Fixed(rho_spread_surface, 3)},
               {"views_mapped", std::to_string(walk.size())}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
