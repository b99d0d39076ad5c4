// One active-perception episode on a simulated scene (paper §4.1, reference activengf_eslam.md
// §6): the scene observes a start view, then for each step a policy picks the next view among
// the unvisited perception-space views on the 9–11 cm ring around the current one
// (planning::RingCandidates), the sensor renders it and the scene observes it; after every
// observation the scene detects grasps and they are scored against the simulator's truth (AP
// under the graspnetAPI and the 5-per-object protocols, eval/detection_score.h).
//
// The all-views bound maps `all_views_count` views spread evenly over the perception space
// (views i·size/count, the start view first) and is scored once, recorded as the episode's
// last step.
//
// Every policy of one scene sees the same frames: a view's sensor noise is seeded by the view
// index and EpisodeConfig::seed, so runs with identical configs give identical episodes (the
// timings aside; the mapper is deterministic for a fixed thread count).
//
// Frames: W = the table frame of the simulated scene; camera centres in metres.
// Thread safety: RunEpisode may run for several scenes at once (separate EpisodeWorlds).
#ifndef NGF_ACTIVE_EPISODE_H_
#define NGF_ACTIVE_EPISODE_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/eval/detection_score.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/graspness/graspness_model.h"
#include "ngf/planning/candidates.h"
#include "ngf/scene/scene.h"
#include "ngf/sim/object_library.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/sim_world.h"

namespace ngf::active {

// A next-best-view policy of PlanNext, or the all-views bound.
struct EpisodePolicy {
  bool all_views = false;
  scene::PlanPolicy plan = scene::PlanPolicy::kGraspnessInconsistency;
  std::string name() const;  // PlanPolicyName, or "all_views"
};
// A PlanPolicy name or "all_views"; InvalidArgument naming the value otherwise.
absl::StatusOr<EpisodePolicy> ParseEpisodePolicy(const std::string& name);
// Every policy with the bound last: ours first, then the baselines.
std::vector<EpisodePolicy> AllEpisodePolicies();

struct EpisodeConfig {
  int steps = 10;      // planning steps after the start view (the paper's 10)
  int start_view = 0;  // perception-space index, the same for every policy
  int all_views_count = 64;
  planning::RingOptions ring;
  // The policy's options (`policy` and `seed` are set per episode); the D435's 1280×720
  // intrinsics are the planning camera, so downsample 8 renders 160×90.
  scene::PlanOptions plan;
  grasp::DetectionConfig detection;
  // Grasps scoring ≥ stop.min_grasp_score are counted per step; the stop hint is raised once
  // there are stop.min_grasps of them (recorded; the episode still runs every step).
  scene::StopRule stop{.min_grasps = 10, .min_grasp_score = 0.5, .min_gain = 0};
  sim::SensorConfig sensor;  // the frames; default 640×360 with noise (see DefaultSensor)
  scene::SceneConfig scene;
  eval::ContactModel contacts = eval::ContactModel::kMesh;
  uint64_t seed = 0;  // sensor noise and the random policy
  EpisodeConfig();
  absl::Status Validate() const;
};

// The sensor of an episode: config.sensor with config.seed; frame seed = the view index.
sim::SensorConfig EpisodeSensorConfig(const EpisodeConfig& config);

// What one observation of the episode gave.
struct EpisodeStep {
  int step = 0;        // 0 = the start view; all_views: `steps`
  int view = -1;       // perception-space index observed (−1: no candidate, nothing observed)
  int views = 0;       // views observed so far
  int candidates = 0;  // ring candidates scored (0 at step 0)
  double gain = 0;     // the chosen candidate's gain (NaN at step 0 and without a choice)
  Vec3d camera_W = Vec3d::Zero();  // camera centre of `view` (the last observed one if −1)
  eval::DetectionScore score;
  int good_grasps = 0;  // grasps scoring ≥ stop.min_grasp_score
  bool stop_hint = false;
  double plan_ms = 0, observe_ms = 0, detect_ms = 0, eval_ms = 0;
};

struct EpisodeResult {
  int scene_id = 0;
  std::string split;   // sim::ScenePartition: "test_seen", "test_similar", "test_novel"
  std::string policy;  // EpisodePolicy::name()
  std::vector<EpisodeStep> steps;
};

// A simulated scene with what an episode needs besides the policy: the world, its evaluator,
// the perception space and the graspness model. Immutable; shared by the episodes of a scene.
struct EpisodeWorld {
  int scene_id = 0;
  std::string split;
  std::shared_ptr<const sim::SimWorld> world;
  std::shared_ptr<const eval::EvalScene> truth;
  std::shared_ptr<const sim::PerceptionSpace> space;
  std::shared_ptr<const graspness::GraspnessModel> model;
  // Generates scene `scene_id` (sim::GenerateScene, variant 0) and its evaluator (with SDFs
  // computed from the meshes for ContactModel::kGraspNet).
  static absl::StatusOr<EpisodeWorld> Create(std::shared_ptr<sim::ObjectLibrary> library,
                                             int scene_id,
                                             std::shared_ptr<const graspness::GraspnessModel> model,
                                             eval::ContactModel contacts);
};

// Runs one episode; `on_step` (optional) sees each step as it completes, `scene_out`
// (optional) receives the scene at the end (the demo writes its mesh). Errors: the config's,
// and those of the scene, the sensor, PlanNext and the evaluator, annotated with the step.
absl::StatusOr<EpisodeResult> RunEpisode(
    const EpisodeWorld& world, const EpisodePolicy& policy, const EpisodeConfig& config,
    const std::function<void(const EpisodeStep&)>& on_step = nullptr,
    std::unique_ptr<scene::Scene>* scene_out = nullptr);

}  // namespace ngf::active

#endif  // NGF_ACTIVE_EPISODE_H_
