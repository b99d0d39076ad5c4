// Shared set-up of the mapping commands (`ngf map`, `ngf demo`): flags → the
// view sequence, the graspness model and the scene configuration, plus the
// report of one mapping run.
#ifndef NGF_CLI_MAP_SETUP_H_
#define NGF_CLI_MAP_SETUP_H_

#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/cli/args.h"
#include "ngf/cli/sim_setup.h"
#include "ngf/scene/sim_mapping.h"

namespace ngf::cli {

// --views LIST | --all | --even N | --walk START:STEPS (random ring walk,
// --walk-seed N); `fallback_walk` {start, steps} when none is given.
absl::StatusOr<std::vector<int>> MapViewsFromArgs(const Args& args,
                                                  const sim::PerceptionSpace& space,
                                                  std::pair<int, int> fallback_walk);

// What a mapping command maps: the simulated scene (SetUpScene), the
// perception space and the views (MapViewsFromArgs).
struct MapInputs {
  SimSetup setup;
  sim::PerceptionSpace space;
  std::vector<int> views;
};
absl::StatusOr<MapInputs> MapInputsFromArgs(const Args& args, std::pair<int, int> fallback_walk);

// --graspness onnx|gt|geometric|none (default onnx): the ONNX network (the shipped
// model or --graspness-model FILE), the simulator's ground truth (labels are computed
// once and cached, --cache DIR), the geometric model, or no graspness training. The
// ground truth is also built to score onnx and geometric unless --no-eval.
struct GraspnessSetup {
  std::shared_ptr<const sim::SceneGroundTruth> ground_truth;  // null for none
  std::shared_ptr<const graspness::GraspnessModel> model;
};
absl::StatusOr<GraspnessSetup> GraspnessFromArgs(const Args& args, const sim::SimWorld& world);
// The models that need no simulator: --graspness onnx (with --graspness-model FILE), geometric
// or none (null); InvalidArgument for gt or another kind.
absl::StatusOr<std::shared_ptr<const graspness::GraspnessModel>> GraspnessModelFromArgs(
    const Args& args);

// --iterations-first N, --iterations N, --rays N, --mapper-seed N, --threads N,
// --voxel M on top of the DESIGN defaults.
absl::StatusOr<scene::SceneConfig> SceneConfigFromArgs(const Args& args);

// The flags the helpers in this file read (the view choice, graspness, mapper, sensor and
// evaluation flags), with their ranges.
FlagSpecs MapFlags();

// One mapping run from flags: sensor (--downsample default 2), scene config,
// graspness model, then MapSimViews over `views` printing one line per view
// to `out` after a header naming `command`.
struct MappingSession {
  sim::SensorConfig sensor;
  GraspnessSetup grasp;
  std::unique_ptr<scene::Scene> scene;
  scene::SimMappingResult result;
};
absl::StatusOr<MappingSession> RunMapping(const std::string& command, const Args& args,
                                          const MapInputs& in, std::ostream& out);

// Per-view line, printed by the on_view callback.
void PrintObserveLine(std::ostream& out, int step, int view, const scene::SceneObserveStats& s);
// Quality summary of a run.
void PrintQuality(std::ostream& out, const scene::SimMappingResult& r);

// Writes mesh_graspness.ply, mesh_rgb.ply and view_XXXX_{depth,rgb,graspness}.png.
absl::Status WriteMappingOutputs(const std::string& dir, const scene::Scene& scene,
                                 const std::vector<int>& views,
                                 const scene::SimMappingResult& result);

// Writes the scene's mesh (appearance colours) with the gripper meshes of the best
// `max_grippers` of `grasps_W` as one PLY.
absl::Status WriteGraspsPly(const std::string& path, const scene::Scene& scene,
                            const grasp::GraspGroup& grasps_W, size_t max_grippers);

}  // namespace ngf::cli

#endif  // NGF_CLI_MAP_SETUP_H_
