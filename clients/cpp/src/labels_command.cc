// ngf labels: build the grasp-label caches (objects of a split, and the
// collision labels of chosen scenes), with progress.
#include <iostream>
#include <memory>

#include "absl/strings/str_format.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/progress.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/sim/ground_truth.h"
#include "ngf/sim/object_library.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::cli {
namespace {

constexpr const char* kUsage =
    "usage: ngf labels [--split seen|similar|novel|all] [--ids 0,3,5-7] [--scenes 100-129]\n"
    "                  [--seed N] [--cache DIR] [--max-points N] [--objects DIR]\n"
    "  Computes (or finds cached) the object grasp labels of the split's objects (or --ids),\n"
    "  then the scene collision labels and graspness of --scenes. Cache: --cache, else\n"
    "  $NGF_CACHE_DIR, else $XDG_CACHE_HOME/ngf, else ~/.cache/ngf.\n";

int Fail(const absl::Status& st) { return FailCommand("labels", st); }

}  // namespace

int RunLabelsCommand(int argc, char** argv) {
  const absl::StatusOr<Args> parsed =
      Args::Parse(argc, argv, 2,
                  {{"split", StringFlag()},
                   {"ids", IntListFlag(0, 100000, 10000)},
                   {"scenes", IntListFlag(0, sim::kNumGraspNetScenes - 1, 190)},
                   {"seed", IntFlag(0, kMaxFlagInteger)},
                   {"cache", StringFlag()},
                   {"max-points", IntFlag(1, 100000)},
                   {"objects", StringFlag()}});
  if (!parsed.ok()) return Fail(parsed.status());
  const Args& args = *parsed;
  if (args.GetBool("help")) {
    std::cout << kUsage;
    return 0;
  }
  auto library = sim::ObjectLibrary::Load(ResolveObjectsDir(args));
  if (!library.ok()) return Fail(library.status());
  sim::GroundTruthConfig cfg;
  cfg.cache_dir = args.GetString("cache", sim::DefaultCacheDir());
  auto max_points = args.GetInt("max-points", cfg.label_params.max_points);
  if (!max_points.ok()) return Fail(max_points.status());
  cfg.label_params.max_points = static_cast<int>(*max_points);
  auto seed = args.GetInt("seed", 0);
  if (!seed.ok()) return Fail(seed.status());

  std::vector<int> ids;
  if (args.Has("ids")) {
    auto list = args.GetIntList("ids", {});
    if (!list.ok()) return Fail(list.status());
    ids = *list;
  } else if (args.Has("split") || !args.Has("scenes")) {
    const std::string split = args.GetString("split", "all");
    if (split == "all") {
      for (int i = 0; i < (*library)->size(); ++i) ids.push_back(i);
    } else {
      auto s = sim::ParseSplit(split);
      if (!s.ok()) return Fail(s.status());
      ids = (*library)->IdsInSplit(*s);
    }
  }
  std::cout << "cache: " << cfg.cache_dir << "\n";
  for (int id : ids) {
    auto obj = (*library)->Get(id);
    if (!obj.ok()) return Fail(obj.status());
    std::unique_ptr<Progress> progress;  // created on the first callback (cache misses only)
    Timer t;
    auto labels = sim::ObjectLabels(**obj, cfg, [&](const std::string&, size_t d, size_t n) {
      if (!progress) {
        progress = std::make_unique<Progress>(absl::StrFormat("labels %s", (*obj)->info.name),
                                              static_cast<int>(n));
      }
      progress->Update(static_cast<int>(d));
    });
    progress.reset();
    if (!labels.ok()) return Fail(labels.status());
    size_t valid = 0, free = 0;
    for (const auto& g : (*labels)->labels) {
      valid += g.valid();
      free += g.valid() && !g.self_collision();
    }
    std::cout << absl::StrFormat(
        "object %2d %-22s %4d points, %5.1f%% valid, %5.1f%% valid and collision-free, %.1f s\n",
        id, (*obj)->info.name, (*labels)->num_points(), 100.0 * valid / (*labels)->labels.size(),
        100.0 * free / (*labels)->labels.size(), t.ElapsedSeconds());
  }
  auto scenes = args.GetIntList("scenes", {});
  if (!scenes.ok()) return Fail(scenes.status());
  for (int scene_id : *scenes) {
    auto scene = sim::GenerateScene(**library, scene_id, static_cast<uint64_t>(*seed));
    if (!scene.ok()) return Fail(scene.status());
    auto world = sim::SimWorld::Create(*library, *scene);
    if (!world.ok()) return Fail(world.status());
    Timer t;
    auto gt = sim::SceneGroundTruth::Build(**world, cfg,
                                           [](const std::string& stage, size_t d, size_t n) {
                                             if (stage == "scene collisions" && d == 0)
                                               std::cerr << "scene collisions...\n";
                                             (void)n;
                                           });
    if (!gt.ok()) return Fail(gt.status());
    double mean = 0;
    size_t n = 0;
    for (size_t i = 0; i < (*gt)->num_objects(); ++i) {
      for (float g : (*gt)->point_graspness(i)) {
        mean += g;
        ++n;
      }
    }
    std::cout << absl::StrFormat("scene %d: %d objects, mean point graspness %.4f, %.1f s\n",
                                 scene_id, (*gt)->num_objects(), n ? mean / n : 0.0,
                                 t.ElapsedSeconds());
  }
  return 0;
}

}  // namespace ngf::cli
