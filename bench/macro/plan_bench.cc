// `ngf bench plan` (issue 13): the latency of Scene::PlanNext with the graspness-inconsistency
// policy. Workload: simulated test-seen scene 100 mapped from view 0 and a ring walk (seed 0;
// 3 steps, --quick 1) at 640×360 with the shipped ONNX graspness model; then --candidates N
// (default 16) spherical-cap candidates 10 cm from the last view, each rendered from the field
// at 1/8 of the D435's 1280×720 (160×90, rays guided by the mesh), the ONNX model on the
// rendered depth, the inconsistency gain; --repeats times (default 7), medians, by stage.
#include <ostream>
#include <vector>

#include "absl/strings/str_format.h"
#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/planning/candidates.h"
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
  std::vector<double> total, render, model_ms;
  scene::PlanResult last;
  for (int r = 0; r < repeats; ++r) {
    NGF_ASSIGN_OR_RETURN(last, scene->PlanNext(K, candidates));
    total.push_back(last.total_ms);
    render.push_back(last.render_ms);
    model_ms.push_back(last.model_ms);
  }
  out << absl::StrFormat(
      "plan: %d candidates at 160x90: %.1f ms median total (render %.1f, model %.1f), %.2f ms "
      "per candidate; chose %d (gain %.4f)\n",
      candidates.size(), Median(total), Median(render), Median(model_ms),
      Median(total) / candidates.size(), last.choice, last.chosen() ? last.chosen()->gain : 0.0);
  PrintResult(out, "plan",
              {{"candidates", std::to_string(candidates.size())},
               {"total_ms", Fixed(Median(total), 1)},
               {"render_ms", Fixed(Median(render), 1)},
               {"model_ms", Fixed(Median(model_ms), 1)},
               {"views_mapped", std::to_string(walk.size())}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
