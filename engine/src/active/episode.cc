// RunEpisode: observe → plan → observe … with detection and AP after every observation.
#include "ngf/active/episode.h"

#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/sim/scene_generator.h"

namespace ngf::active {

std::string EpisodePolicy::name() const {
  return all_views ? "all_views" : scene::PlanPolicyName(plan);
}

absl::StatusOr<EpisodePolicy> ParseEpisodePolicy(const std::string& name) {
  if (name == "all_views") return EpisodePolicy{.all_views = true};
  auto plan = scene::ParsePlanPolicy(name);
  if (!plan.ok()) {
    return InvalidArgument("policy '", name, "': a next-best-view policy (",
                           plan.status().message(), ") or all_views");
  }
  return EpisodePolicy{.all_views = false, .plan = *plan};
}

std::vector<EpisodePolicy> AllEpisodePolicies() {
  std::vector<EpisodePolicy> all;
  for (scene::PlanPolicy p : scene::kAllPlanPolicies)
    all.push_back({.all_views = false, .plan = p});
  all.push_back({.all_views = true});
  return all;
}

EpisodeConfig::EpisodeConfig() {
  // The benchmark frames: the D435 at half resolution (640×360) with the sensor's noise.
  auto half = sensor.intrinsics.Downsampled(2);
  if (half.ok()) sensor.intrinsics = *half;
}

absl::Status EpisodeConfig::Validate() const {
  if (steps < 0 || steps > 1000)
    return InvalidArgument("EpisodeConfig.steps = ", steps, " is outside [0, 1000]");
  if (all_views_count < 1 || all_views_count > 100000) {
    return InvalidArgument("EpisodeConfig.all_views_count = ", all_views_count,
                           " is outside [1, 100000]");
  }
  NGF_RETURN_IF_ERROR(plan.Validate());
  NGF_RETURN_IF_ERROR(detection.Validate());
  NGF_RETURN_IF_ERROR(stop.Validate());
  NGF_RETURN_IF_ERROR(sensor.intrinsics.Validate());
  return scene.Validate();
}

sim::SensorConfig EpisodeSensorConfig(const EpisodeConfig& config) {
  sim::SensorConfig s = config.sensor;
  s.seed = config.seed;
  return s;
}

absl::StatusOr<EpisodeWorld> EpisodeWorld::Create(
    std::shared_ptr<sim::ObjectLibrary> library, int scene_id,
    std::shared_ptr<const graspness::GraspnessModel> model, eval::ContactModel contacts) {
  EpisodeWorld w;
  w.scene_id = scene_id;
  NGF_ASSIGN_OR_RETURN(w.split, sim::ScenePartition(scene_id));
  NGF_ASSIGN_OR_RETURN(const sim::SimScene generated, sim::GenerateScene(*library, scene_id, 0));
  NGF_ASSIGN_OR_RETURN(w.world, sim::SimWorld::Create(std::move(library), generated));
  eval::EvalSceneOptions truth_options;
  if (contacts == eval::ContactModel::kGraspNet) {
    truth_options.sdf_loader = eval::ComputedSdfLoader();
  }
  NGF_ASSIGN_OR_RETURN(eval::EvalScene truth,
                       eval::EvalScene::FromSimWorld(*w.world, truth_options));
  w.truth = std::make_shared<const eval::EvalScene>(std::move(truth));
  NGF_ASSIGN_OR_RETURN(sim::PerceptionSpace space, sim::PerceptionSpace::Create());
  w.space = std::make_shared<const sim::PerceptionSpace>(std::move(space));
  w.model = std::move(model);
  return w;
}

namespace {

// The episode's scene with its sensor, observing views and scoring its detections.
class EpisodeRun {
 public:
  EpisodeRun(const EpisodeWorld& world, const EpisodeConfig& config)
      : world_(world), config_(config), sensor_(EpisodeSensorConfig(config)) {}

  absl::Status Start() {
    NGF_ASSIGN_OR_RETURN(scene_, scene::Scene::Create(config_.scene, world_.model));
    return absl::OkStatus();
  }

  // Renders and observes view `v` (added to the visited views); the time goes to step->observe_ms.
  absl::Status Observe(int v, EpisodeStep* step) {
    NGF_ASSIGN_OR_RETURN(const SE3 pose, world_.space->Pose(v));
    NGF_ASSIGN_OR_RETURN(const RgbdFrame frame,
                         sensor_.Render(*world_.world, pose, static_cast<uint64_t>(v)));
    NGF_ASSIGN_OR_RETURN(const scene::SceneObserveStats stats, scene_->Observe(frame));
    step->observe_ms += stats.total_ms;
    step->view = v;
    step->camera_W = pose.t();
    visited_.push_back(v);
    return absl::OkStatus();
  }

  // Detection and its score into `step`.
  absl::Status Score(EpisodeStep* step) const {
    step->views = static_cast<int>(visited_.size());
    Timer t_detect;
    NGF_ASSIGN_OR_RETURN(const grasp::GraspGroup grasps, scene_->Detect(config_.detection));
    step->detect_ms = t_detect.ElapsedMs();
    Timer t_eval;
    NGF_ASSIGN_OR_RETURN(step->score,
                         eval::ScoreDetection(*world_.truth, grasps, config_.contacts));
    step->eval_ms = t_eval.ElapsedMs();
    step->good_grasps = 0;
    for (const grasp::Grasp& g : grasps) {
      if (g.score >= config_.stop.min_grasp_score) ++step->good_grasps;
    }
    step->stop_hint = config_.stop.min_grasps > 0 && step->good_grasps >= config_.stop.min_grasps;
    return absl::OkStatus();
  }

  // One planning step from the last visited view; without a candidate nothing is observed
  // (view −1).
  absl::Status PlanAndObserve(const EpisodePolicy& policy, int step_index, EpisodeStep* step) {
    NGF_ASSIGN_OR_RETURN(
        const std::vector<planning::CandidateView> candidates,
        planning::RingCandidates(world_.space->poses(), world_.space->pose(visited_.back()),
                                 visited_, config_.ring));
    scene::PlanOptions options = config_.plan;
    options.policy = policy.plan;
    options.seed = config_.seed * 1000003ULL + static_cast<uint64_t>(step_index);
    NGF_ASSIGN_OR_RETURN(const scene::PlanResult plan,
                         scene_->PlanNext(CameraIntrinsics::RealSenseD435(), candidates, options));
    step->plan_ms = plan.total_ms;
    step->candidates = static_cast<int>(candidates.size());
    if (plan.chosen() == nullptr) {
      step->view = -1;
      step->gain = std::numeric_limits<double>::quiet_NaN();
      step->camera_W = world_.space->pose(visited_.back()).t();
      return absl::OkStatus();
    }
    step->gain = plan.chosen()->gain;
    return Observe(plan.chosen()->view.view_index, step);
  }

  std::unique_ptr<scene::Scene> TakeScene() { return std::move(scene_); }

 private:
  const EpisodeWorld& world_;
  const EpisodeConfig& config_;
  const sim::RgbdSensor sensor_;
  std::unique_ptr<scene::Scene> scene_;
  std::vector<int> visited_;
};

}  // namespace

absl::StatusOr<EpisodeResult> RunEpisode(const EpisodeWorld& world, const EpisodePolicy& policy,
                                         const EpisodeConfig& config,
                                         const std::function<void(const EpisodeStep&)>& on_step,
                                         std::unique_ptr<scene::Scene>* scene_out) {
  NGF_RETURN_IF_ERROR(config.Validate());
  if (config.start_view < 0 || config.start_view >= world.space->size()) {
    return InvalidArgument("EpisodeConfig.start_view = ", config.start_view, " is outside [0, ",
                           world.space->size(), ")");
  }
  EpisodeResult result;
  result.scene_id = world.scene_id;
  result.split = world.split;
  result.policy = policy.name();
  EpisodeRun run(world, config);
  NGF_RETURN_IF_ERROR(run.Start());
  auto finish = [&](EpisodeStep step) {
    if (on_step) on_step(step);
    result.steps.push_back(std::move(step));
  };
  const auto at_step = [&](int s) {
    return absl::StrCat("scene ", world.scene_id, " ", policy.name(), " step ", s);
  };
  if (policy.all_views) {
    EpisodeStep step;
    step.step = config.steps;
    step.gain = std::numeric_limits<double>::quiet_NaN();
    const int n = std::min(config.all_views_count, world.space->size());
    for (int i = 0; i < n; ++i) {
      const int v = (config.start_view +
                     static_cast<int>(static_cast<int64_t>(i) * world.space->size() / n)) %
                    world.space->size();
      auto st = run.Observe(v, &step);
      if (!st.ok()) return Annotate(st, at_step(config.steps));
    }
    auto st = run.Score(&step);
    if (!st.ok()) return Annotate(st, at_step(config.steps));
    finish(std::move(step));
  } else {
    EpisodeStep start;
    start.gain = std::numeric_limits<double>::quiet_NaN();
    absl::Status st = run.Observe(config.start_view, &start);
    if (st.ok()) st = run.Score(&start);
    if (!st.ok()) return Annotate(st, at_step(0));
    finish(std::move(start));
    for (int s = 1; s <= config.steps; ++s) {
      EpisodeStep step;
      step.step = s;
      st = run.PlanAndObserve(policy, s, &step);
      if (st.ok()) st = run.Score(&step);
      if (!st.ok()) return Annotate(st, at_step(s));
      finish(std::move(step));
    }
  }
  if (scene_out != nullptr) *scene_out = run.TakeScene();
  return result;
}

}  // namespace ngf::active
