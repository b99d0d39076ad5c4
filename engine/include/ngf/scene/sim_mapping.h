// Maps views of a simulated scene through the Scene facade and measures the
// result against the simulator's truth: the loop behind `ngf map`, the demo
// and the mapping benchmarks.
//
// For each view index (perception space, sim/perception_space.h): the sensor
// renders the frame (with its noise model), Scene::Observe trains on it (the
// scene's graspness model supplies the target), and the caller's callback sees
// the per-stage statistics. With `evaluate`, every observed view is rendered
// from the field at `eval_downsample` of the D435 resolution and compared with
// a noise-free render of the same camera (eval/mapping_quality.h): depth L1 on
// object pixels, and graspness against the ground truth's normalised pixel
// graspness when `ground_truth` is given; then the mesh is compared with the
// true scene surface.
#ifndef NGF_SCENE_SIM_MAPPING_H_
#define NGF_SCENE_SIM_MAPPING_H_

#include <functional>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/eval/mapping_quality.h"
#include "ngf/scene/scene.h"
#include "ngf/sim/ground_truth.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/sim_world.h"

namespace ngf::scene {

struct SimMappingOptions {
  sim::SensorConfig sensor;  // the frames the scene observes
  bool evaluate = true;
  int eval_downsample = 4;      // truth frames and field renders for the view quality
  size_t mesh_samples = 20000;  // per side of the mesh comparison (0 = skip it)
  uint64_t seed = 0;            // mesh sampling
  // Called after each Observe with (step, view index, stats).
  std::function<void(int, int, const SceneObserveStats&)> on_view;
};

struct SimMappingResult {
  std::vector<SceneObserveStats> stats;  // one per view
  eval::ViewQuality views;               // summed over the observed views (if evaluated)
  std::optional<eval::MeshQuality> mesh;
  std::vector<mapping::RenderedView> renders;  // per view (if evaluated)
  std::vector<RgbdFrame> truths;               // the noise-free frames they were compared with
  double map_s = 0, eval_s = 0;
};

absl::StatusOr<SimMappingResult> MapSimViews(const sim::SimWorld& world,
                                             const sim::PerceptionSpace& space,
                                             const std::vector<int>& views,
                                             const sim::SceneGroundTruth* ground_truth,
                                             const SimMappingOptions& options, Scene* scene);

}  // namespace ngf::scene

#endif  // NGF_SCENE_SIM_MAPPING_H_
