// `ngf bench detect` and `ngf bench detect-quality` (issue 12).
//
// detect: the speed of Scene::Detect-style detection with 1024 seeds, split by stage (seeds,
// detector build, candidates, collision, NMS). Workload: simulated test-seen scene 100 mapped
// from view 0 and a 10-step ring walk (seed 0; --quick 3 steps) with the ground-truth graspness
// model, 640×360 frames; Scene::Detect on its reconstructed mesh (reusing the scene's ray scene)
// with T = 0 so that farthest-point sampling always takes 1024 seeds, and DetectGrasps on the
// true mesh with ground-truth graspness (building its own), each --repeats times (default 7);
// medians.
//
// detect-quality: AP / AP0.8 / AP0.4 under the graspnetAPI and the 5-per-object protocols after
// 1, 11 and 64 views of a ring walk from view 0 (seed 0), on --scenes (default five per test
// split: 100-104, 130-134, 160-164), with the chosen graspness model (--graspness onnx|gt|
// geometric, default onnx) and seed threshold (--threshold T, default 0.1); beside it, per
// scene, the detector on the true mesh with ground-truth graspness (the ceiling) and, after the
// last checkpoint, the Fig. 5 comparison sampler (graspness predicted by the same model on depth
// rendered from the reconstructed mesh at the observed views). --contacts mesh|graspnet picks the
// force-closure contact model of the scores (graspnet: dex-net on SDFs computed from the meshes).
#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/eval/detection_score.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/grasp/grasp_detector.h"
#include "ngf/graspness/geometric_model.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/scene/geometry_graspness.h"
#include "ngf/scene/scene.h"
#include "ngf/scene/sim_mapping.h"
#include "ngf/sim/ground_truth.h"
#include "ngf/sim/ground_truth_mesh.h"
#include "ngf/sim/ground_truth_model.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::bench {
namespace {

// A simulated scene with its labels.
struct SimScene {
  std::shared_ptr<const sim::SimWorld> world;
  std::shared_ptr<const sim::SceneGroundTruth> truth;
};

absl::StatusOr<SimScene> LoadScene(const std::shared_ptr<sim::ObjectLibrary>& library, int id) {
  SimScene s;
  NGF_ASSIGN_OR_RETURN(const sim::SimScene scene, sim::GenerateScene(*library, id, 0));
  NGF_ASSIGN_OR_RETURN(s.world, sim::SimWorld::Create(library, scene));
  sim::GroundTruthConfig gt;
  gt.cache_dir = sim::DefaultCacheDir();
  NGF_ASSIGN_OR_RETURN(s.truth, sim::SceneGroundTruth::Build(*s.world, gt));
  return s;
}

// Maps `views` of the scene into `scene` (sensor at 640×360 with noise, no evaluation).
absl::Status MapViews(const SimScene& s, const sim::PerceptionSpace& space,
                      const std::vector<int>& views, scene::Scene* scene) {
  scene::SimMappingOptions opt;
  NGF_ASSIGN_OR_RETURN(opt.sensor.intrinsics, opt.sensor.intrinsics.Downsampled(2));
  opt.evaluate = false;
  return scene::MapSimViews(*s.world, space, views, s.truth.get(), opt, scene).status();
}

void PrintTimings(std::ostream& out, const std::string& mesh,
                  const std::vector<grasp::DetectionStats>& runs) {
  auto median = [&](auto field) {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(field(r));
    return Median(v);
  };
  const grasp::DetectionStats& last = runs.back();
  PrintResult(
      out, "detect",
      {{"mesh", mesh},
       {"seeds", std::to_string(last.detect.seeds)},
       {"median_s", Fixed(median([](const auto& r) { return r.total_ms; }) / 1e3, 3)},
       {"seeds_ms", Fixed(median([](const auto& r) { return r.seeds_ms; }), 1)},
       {"build_ms", Fixed(median([](const auto& r) { return r.build_ms; }), 1)},
       {"candidates_ms", Fixed(median([](const auto& r) { return r.detect.candidates_ms; }), 1)},
       {"collision_ms", Fixed(median([](const auto& r) { return r.detect.collision_ms; }), 1)},
       {"nms_ms", Fixed(median([](const auto& r) { return r.detect.nms_ms; }), 1)},
       {"candidates", std::to_string(last.detect.candidates)},
       {"grasps", std::to_string(last.detect.grasps)},
       {"repeats", std::to_string(runs.size())}});
}

using DetectFn = std::function<absl::StatusOr<grasp::GraspGroup>(grasp::DetectionStats*)>;

absl::Status TimeDetection(std::ostream& out, const std::string& what, const DetectFn& detect,
                           int repeats) {
  std::vector<grasp::DetectionStats> runs;
  for (int r = 0; r < repeats; ++r) {
    grasp::DetectionStats stats;
    NGF_RETURN_IF_ERROR(detect(&stats).status());
    runs.push_back(stats);
    out << absl::StrFormat("  %s run %d: %.1f ms (%d seeds, %d grasps)\n", what, r, stats.total_ms,
                           stats.detect.seeds, stats.detect.grasps);
  }
  PrintTimings(out, what, runs);
  return absl::OkStatus();
}

// --graspness for the quality benchmark.
absl::StatusOr<std::shared_ptr<const graspness::GraspnessModel>> QualityModel(const BenchOptions& o,
                                                                              const SimScene& s) {
  const std::string kind = StringFlag(o, "graspness", "onnx");
  if (kind == "gt") return std::make_shared<sim::GroundTruthGraspnessModel>(s.truth);
  if (kind == "geometric") {
    NGF_ASSIGN_OR_RETURN(std::shared_ptr<const graspness::GraspnessModel> m,
                         graspness::GeometricGraspnessModel::Create());
    return m;
  }
  if (kind == "onnx") {
    NGF_ASSIGN_OR_RETURN(
        std::shared_ptr<const graspness::GraspnessModel> m,
        graspness::OnnxGraspnessModel::Load(graspness::DefaultGraspnessModelPath()));
    return m;
  }
  return InvalidArgument("--graspness must be onnx, gt or geometric, got '", kind, "'");
}

absl::StatusOr<std::vector<int>> ScenesFlag(const BenchOptions& o) {
  return ParseTestScenes(StringFlag(o, "scenes", "100-104,130-134,160-164"), "scenes");
}

// Sums of scores per (split, row name), averaged at the end.
struct ScoreTable {
  std::map<std::pair<std::string, std::string>, std::vector<eval::DetectionScore>> rows;
  void Add(const std::string& split, const std::string& row, const eval::DetectionScore& s) {
    rows[{split, row}].push_back(s);
  }
};

absl::Status ScoreAndPrint(std::ostream& out, ScoreTable& table, const std::string& split,
                           int scene_id, const std::string& row, const eval::EvalScene& truth,
                           const grasp::GraspGroup& grasps, eval::ContactModel contacts) {
  NGF_ASSIGN_OR_RETURN(const eval::DetectionScore score,
                       eval::ScoreDetection(truth, grasps, contacts));
  out << absl::StrFormat("  scene %d %-14s %s\n", scene_id, row, eval::FormatDetectionScore(score));
  out.flush();
  table.Add(split, row, score);
  return absl::OkStatus();
}

// One scene of the quality benchmark: the walk with detection at each checkpoint, the
// comparison sampler at the last, and the ceiling.
absl::Status QualityScene(std::ostream& out, const BenchOptions& o,
                          const std::shared_ptr<sim::ObjectLibrary>& library, int id,
                          const std::vector<int>& checkpoints, ScoreTable& table) {
  NGF_ASSIGN_OR_RETURN(const SimScene s, LoadScene(library, id));
  NGF_ASSIGN_OR_RETURN(const std::string split, sim::ScenePartition(id));
  NGF_ASSIGN_OR_RETURN(const eval::ContactModel contacts, ContactsFlag(o));
  eval::EvalSceneOptions truth_options;
  if (contacts == eval::ContactModel::kGraspNet)
    truth_options.sdf_loader = eval::ComputedSdfLoader();
  NGF_ASSIGN_OR_RETURN(const eval::EvalScene truth,
                       eval::EvalScene::FromSimWorld(*s.world, truth_options));
  NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
  NGF_ASSIGN_OR_RETURN(const std::vector<int> walk,
                       space.RandomWalk(0, checkpoints.back() - 1, /*seed=*/0));
  NGF_ASSIGN_OR_RETURN(const auto model, QualityModel(o, s));
  NGF_ASSIGN_OR_RETURN(auto scene, scene::Scene::Create(scene::SceneConfig{}, model));
  grasp::DetectionConfig config;
  NGF_ASSIGN_OR_RETURN(const double threshold,
                       NumberFlag<double>(o, "threshold", config.seeds.threshold, 0.0, 1.0));
  config.seeds.threshold = static_cast<float>(threshold);
  int mapped = 0;
  for (int n : checkpoints) {
    Timer t;
    NGF_RETURN_IF_ERROR(
        MapViews(s, space, std::vector<int>(walk.begin() + mapped, walk.begin() + n), scene.get()));
    mapped = n;
    NGF_ASSIGN_OR_RETURN(const grasp::GraspGroup grasps, scene->Detect(config));
    out << absl::StrFormat("  scene %d: %d views mapped (%.1f s)\n", id, n, t.ElapsedSeconds());
    NGF_RETURN_IF_ERROR(ScoreAndPrint(out, table, split, id, absl::StrFormat("%d views", n), truth,
                                      grasps, contacts));
  }
  // Fig. 5: the same model on depth rendered from the mesh at the observed views.
  std::vector<SE3> poses;
  for (int v : walk) poses.push_back(space.pose(v));
  NGF_ASSIGN_OR_RETURN(const CameraIntrinsics K, CameraIntrinsics::RealSenseD435().Downsampled(4));
  NGF_ASSIGN_OR_RETURN(const auto geometric_mesh,
                       scene::GeometryPredictedGraspnessMesh(scene->mesh(), *model, K, poses));
  NGF_ASSIGN_OR_RETURN(const grasp::GraspGroup from_geometry,
                       grasp::DetectGrasps(geometric_mesh, config));
  NGF_RETURN_IF_ERROR(ScoreAndPrint(out, table, split, id,
                                    absl::StrFormat("geometry %d", checkpoints.back()), truth,
                                    from_geometry, contacts));
  NGF_ASSIGN_OR_RETURN(const auto true_mesh, sim::GroundTruthGraspnessMesh(*s.world, *s.truth));
  NGF_ASSIGN_OR_RETURN(const grasp::GraspGroup ceiling, grasp::DetectGrasps(true_mesh, config));
  return ScoreAndPrint(out, table, split, id, "ceiling", truth, ceiling, contacts);
}

void PrintQualityTable(std::ostream& out, const ScoreTable& table, const std::string& model,
                       eval::ContactModel contacts) {
  for (const auto& [key, scores] : table.rows) {
    double ap = 0, ap8 = 0, ap4 = 0, aap = 0, aap8 = 0, aap4 = 0;
    for (const auto& s : scores) {
      ap += s.graspnet.ap, ap8 += s.graspnet.ap_08, ap4 += s.graspnet.ap_04;
      aap += s.active.ap, aap8 += s.active.ap_08, aap4 += s.active.ap_04;
    }
    const double n = static_cast<double>(scores.size());
    std::string row = key.second;
    std::replace(row.begin(), row.end(), ' ', '_');
    PrintResult(out, "detect-quality",
                {{"split", key.first},
                 {"row", row},
                 {"graspness", model},
                 {"contacts", eval::ContactModelName(contacts)},
                 {"scenes", std::to_string(scores.size())},
                 {"AP", Fixed(100 * ap / n, 2)},
                 {"AP0.8", Fixed(100 * ap8 / n, 2)},
                 {"AP0.4", Fixed(100 * ap4 / n, 2)},
                 {"active_AP", Fixed(100 * aap / n, 2)},
                 {"active_AP0.8", Fixed(100 * aap8 / n, 2)},
                 {"active_AP0.4", Fixed(100 * aap4 / n, 2)}});
  }
}

}  // namespace

absl::Status RunDetectBench(const BenchOptions& options, std::ostream& out) {
  NGF_ASSIGN_OR_RETURN(const int repeats,
                       NumberFlag<int>(options, "repeats", options.quick ? 3 : 7, 1, 1000));
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  Timer setup;
  NGF_ASSIGN_OR_RETURN(const SimScene s, LoadScene(library, 100));
  NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
  NGF_ASSIGN_OR_RETURN(const std::vector<int> walk,
                       space.RandomWalk(0, options.quick ? 3 : 10, /*seed=*/0));
  NGF_ASSIGN_OR_RETURN(
      auto scene, scene::Scene::Create(scene::SceneConfig{},
                                       std::make_shared<sim::GroundTruthGraspnessModel>(s.truth)));
  NGF_RETURN_IF_ERROR(MapViews(s, space, walk, scene.get()));
  out << absl::StrFormat("scene 100 mapped from %d views (%.1f s with labels); mesh %d triangles\n",
                         walk.size(), setup.ElapsedSeconds(), scene->mesh()->num_faces());
  grasp::DetectionConfig all_vertices;
  all_vertices.seeds.threshold = 0;  // always 1024 seeds
  NGF_RETURN_IF_ERROR(TimeDetection(
      out, "reconstructed",
      [&](grasp::DetectionStats* st) { return scene->Detect(all_vertices, st); }, repeats));
  NGF_ASSIGN_OR_RETURN(const auto true_mesh, sim::GroundTruthGraspnessMesh(*s.world, *s.truth));
  return TimeDetection(
      out, "true",
      [&](grasp::DetectionStats* st) { return grasp::DetectGrasps(true_mesh, {}, st); }, repeats);
}

absl::Status RunDetectQualityBench(const BenchOptions& options, std::ostream& out) {
  NGF_ASSIGN_OR_RETURN(std::vector<int> ids, ScenesFlag(options));
  if (options.quick) ids.resize(1);
  const std::vector<int> checkpoints =
      options.quick ? std::vector<int>{1, 3} : std::vector<int>{1, 11, 64};
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  const std::string model = StringFlag(options, "graspness", "onnx");
  ScoreTable table;
  for (int id : ids) {
    NGF_RETURN_IF_ERROR(QualityScene(out, options, library, id, checkpoints, table));
  }
  NGF_ASSIGN_OR_RETURN(const eval::ContactModel contacts, ContactsFlag(options));
  PrintQualityTable(out, table, model, contacts);
  return absl::OkStatus();
}

}  // namespace ngf::bench
