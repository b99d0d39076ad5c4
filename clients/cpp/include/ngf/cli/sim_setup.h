// Shared set-up of the simulation commands: flags → library, scene, world,
// sensor. Used by `ngf sim …` and `ngf demo`.
#ifndef NGF_CLI_SIM_SETUP_H_
#define NGF_CLI_SIM_SETUP_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "ngf/cli/args.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/io/json.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::cli {

// The scene flags: --objects DIR, --scene ID (0-189, default 100), --split NAME (default: from
// the id), --seed N (default 0).
FlagSpecs SceneFlags();
// The sensor flags: --downsample F (1-64), --no-noise, --sensor-seed N.
FlagSpecs SensorFlags();

// Flags: SceneFlags().
struct SimSetup {
  std::shared_ptr<sim::ObjectLibrary> library;
  sim::SimScene scene;
  std::shared_ptr<const sim::SimWorld> world;
  double generate_s = 0;
};
absl::StatusOr<SimSetup> SetUpScene(const Args& args);

// The object models of a GraspNet folder's annotations, by --models auto|dataset|library
// (default auto: ROOT/models when it exists, else the ngf object library, --objects DIR):
// meshes (ROOT/models/NNN/nontextured.ply or the library's) and SDFs for the graspnet contact
// model (ROOT/models/NNN/textured.sdf, or computed from the library meshes).
struct GraspNetModels {
  eval::MeshLoader meshes;
  eval::SdfLoader sdfs;
  std::string from;  // a description of the source for messages
};
absl::StatusOr<GraspNetModels> GraspNetModelLoaders(const Args& args, const std::string& root);

// Flags: --downsample F (default `default_downsample`), --no-noise, --sensor-seed N.
absl::StatusOr<sim::SensorConfig> SensorConfigFromArgs(const Args& args,
                                                       int default_downsample = 1);

io::Json SceneToJson(const sim::SimScene& scene, const sim::ObjectLibrary& library);

}  // namespace ngf::cli

#endif  // NGF_CLI_SIM_SETUP_H_
