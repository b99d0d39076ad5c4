#include "ngf/cli/sim_setup.h"

#include <filesystem>

#include "ngf/cli/commands.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"

namespace ngf::cli {

FlagSpecs SceneFlags() {
  return {{"objects", StringFlag()},
          {"scene", IntFlag(0, sim::kNumGraspNetScenes - 1)},
          {"split", StringFlag()},
          {"seed", IntFlag(0, kMaxFlagInteger)}};
}

FlagSpecs SensorFlags() {
  return {{"downsample", IntFlag(1, 64)},
          {"no-noise", BoolFlag()},
          {"sensor-seed", IntFlag(0, kMaxFlagInteger)}};
}

absl::StatusOr<SimSetup> SetUpScene(const Args& args) {
  SimSetup s;
  NGF_ASSIGN_OR_RETURN(s.library, sim::ObjectLibrary::Load(ResolveObjectsDir(args)));
  NGF_ASSIGN_OR_RETURN(const int64_t id, args.GetInt("scene", 100));
  NGF_ASSIGN_OR_RETURN(const int64_t seed, args.GetInt("seed", 0));
  Timer timer;
  if (args.Has("split")) {
    NGF_ASSIGN_OR_RETURN(const sim::ObjectSplit split,
                         sim::ParseSplit(args.GetString("split", "")));
    NGF_ASSIGN_OR_RETURN(s.scene, sim::GenerateScene(*s.library, static_cast<int>(id), split,
                                                     static_cast<uint64_t>(seed)));
  } else {
    NGF_ASSIGN_OR_RETURN(
        s.scene, sim::GenerateScene(*s.library, static_cast<int>(id), static_cast<uint64_t>(seed)));
  }
  s.generate_s = timer.ElapsedSeconds();
  NGF_ASSIGN_OR_RETURN(s.world, sim::SimWorld::Create(s.library, s.scene));
  return s;
}

absl::StatusOr<sim::SensorConfig> SensorConfigFromArgs(const Args& args, int default_downsample) {
  sim::SensorConfig c;
  NGF_ASSIGN_OR_RETURN(const int64_t ds, args.GetInt("downsample", default_downsample));
  auto k = CameraIntrinsics::RealSenseD435().Downsampled(static_cast<int>(ds));
  if (!k.ok()) return Annotate(k.status(), "--downsample");
  c.intrinsics = *k;
  c.noise = !args.GetBool("no-noise");
  NGF_ASSIGN_OR_RETURN(const int64_t seed, args.GetInt("sensor-seed", 0));
  c.seed = static_cast<uint64_t>(seed);
  return c;
}

io::Json SceneToJson(const sim::SimScene& scene, const sim::ObjectLibrary& library) {
  io::Json j;
  j["scene_id"] = scene.scene_id;
  j["split"] = sim::SplitName(scene.split);
  j["seed"] = static_cast<double>(scene.seed);
  io::Json::Array objects;
  for (const auto& o : scene.objects) {
    io::Json jo;
    jo["object_id"] = o.object_id;
    auto info = library.Info(o.object_id);
    jo["name"] = info.ok() ? (*info)->name : std::string("?");
    io::Json::Array m;
    const Mat4d T = o.T_W_O.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) m.push_back(T(r, c));
    }
    jo["T_W_O"] = io::Json(std::move(m));
    objects.push_back(std::move(jo));
  }
  j["objects"] = io::Json(std::move(objects));
  return j;
}

absl::StatusOr<GraspNetModels> GraspNetModelLoaders(const Args& args, const std::string& root) {
  const std::string models = args.GetString("models", "auto");
  bool use_dataset = false;
  if (models == "auto") {
    use_dataset = std::filesystem::is_directory(root + "/models");
  } else if (models == "dataset") {
    use_dataset = true;
  } else if (models != "library") {
    return InvalidArgument("--models must be auto, dataset or library, got '", models, "'");
  }
  GraspNetModels out;
  if (use_dataset) {
    out.from = root + "/models";
    out.meshes = eval::DatasetMeshLoader(root);
    out.sdfs = eval::DatasetSdfLoader(root);
    return out;
  }
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<sim::ObjectLibrary> library,
                       sim::ObjectLibrary::Load(ResolveObjectsDir(args)));
  out.from = "the ngf library " + library->dir();
  out.meshes = eval::LibraryMeshLoader(library);
  out.sdfs = eval::ComputedSdfLoader();
  return out;
}

}  // namespace ngf::cli
