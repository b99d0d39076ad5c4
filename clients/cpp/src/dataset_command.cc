// ngf dataset: the training data of the view-graspness network (sim/graspness_dataset.h) for a
// range of simulated scenes, resumable (complete scene folders are skipped), with progress.
#include <iostream>
#include <string>

#include "absl/strings/str_format.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/progress.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/file.h"
#include "ngf/sim/graspness_dataset.h"
#include "ngf/sim/ground_truth.h"
#include "ngf/sim/object_library.h"
#include "ngf/sim/scene_generator.h"

namespace ngf::cli {
namespace {

constexpr const char* kUsage =
    "usage: ngf dataset [--scenes 0-99] [--views N] [--downsample F] [--no-noise]\n"
    "                   [--out DIR] [--cache DIR] [--objects DIR] [--seed N]\n"
    "  Writes the graspness network's training data: for each scene, N views of the\n"
    "  perception space (default 16) rendered by the RealSense model at 1280x720 / F\n"
    "  (default 4: 320x180; 8: 160x90), the input channels (depth, height, normals), the\n"
    "  ground-truth graspness (raw and normalised) and the object mask, as NPY in\n"
    "  DIR/scene_NNNN/ (default DIR ngf_dataset). Complete scene folders are skipped, so\n"
    "  an interrupted run resumes. Labels are computed once and cached (--cache).\n";

int Fail(const absl::Status& st) { return FailCommand("dataset", st); }

struct DatasetJob {
  std::shared_ptr<sim::ObjectLibrary> library;
  sim::PerceptionSpace space;
  sim::GroundTruthConfig truth;
  CameraIntrinsics intrinsics;
  int views = 16;
  bool noise = true;
  uint64_t seed = 0;
  std::string out;
};

absl::Status WriteScene(const DatasetJob& job, int scene_id, const std::string& dir) {
  NGF_ASSIGN_OR_RETURN(const sim::SimScene scene,
                       sim::GenerateScene(*job.library, scene_id, job.seed));
  NGF_ASSIGN_OR_RETURN(const std::shared_ptr<const sim::SimWorld> world,
                       sim::SimWorld::Create(job.library, scene));
  NGF_ASSIGN_OR_RETURN(const std::shared_ptr<const sim::SceneGroundTruth> truth,
                       sim::SceneGroundTruth::Build(*world, job.truth));
  return sim::WriteGraspnessDatasetScene(*world, *truth, job.space,
                                         sim::DatasetViews(scene_id, job.views, job.space.size()),
                                         job.intrinsics, job.noise, dir);
}

}  // namespace

int RunDatasetCommand(int argc, char** argv) {
  const absl::StatusOr<Args> parsed =
      Args::Parse(argc, argv, 2,
                  {{"scenes", IntListFlag(0, sim::kNumGraspNetScenes - 1, 190)},
                   {"views", IntFlag(1, 256)},
                   {"downsample", IntFlag(1, 64)},
                   {"no-noise", BoolFlag()},
                   {"out", StringFlag()},
                   {"cache", StringFlag()},
                   {"objects", StringFlag()},
                   {"seed", IntFlag(0, kMaxFlagInteger)}});
  if (!parsed.ok()) return Fail(parsed.status());
  const Args& args = *parsed;
  if (args.GetBool("help")) {
    std::cout << kUsage;
    return 0;
  }
  DatasetJob job;
  auto library = sim::ObjectLibrary::Load(ResolveObjectsDir(args));
  if (!library.ok()) return Fail(library.status());
  job.library = *library;
  auto space = sim::PerceptionSpace::Create();
  if (!space.ok()) return Fail(space.status());
  job.space = *space;
  job.truth.cache_dir = args.GetString("cache", sim::DefaultCacheDir());
  auto views = args.GetInt("views", 16);
  auto ds = args.GetInt("downsample", 4);
  auto seed = args.GetInt("seed", 0);
  auto scenes = args.GetIntList("scenes", {});
  for (const absl::Status& st : {views.status(), ds.status(), seed.status(), scenes.status()}) {
    if (!st.ok()) return Fail(st);
  }
  if (scenes->empty()) {
    for (int s = 0; s < 100; ++s) scenes->push_back(s);
  }
  auto K = CameraIntrinsics::RealSenseD435().Downsampled(static_cast<int>(*ds));
  if (!K.ok()) return Fail(Annotate(K.status(), "--downsample"));
  job.intrinsics = *K;
  job.views = static_cast<int>(*views);
  job.noise = !args.GetBool("no-noise");
  job.seed = static_cast<uint64_t>(*seed);
  job.out = args.GetString("out", "ngf_dataset");
  if (absl::Status st = io::EnsureDirectory(job.out); !st.ok()) return Fail(st);

  std::cout << absl::StrFormat("ngf dataset: %d scenes, %d views each at %dx%d%s, into %s/\n",
                               scenes->size(), job.views, K->width, K->height,
                               job.noise ? " with noise" : "", job.out);
  Timer total;
  int written = 0, skipped = 0;
  Progress progress("dataset scenes", static_cast<int>(scenes->size()));
  for (size_t i = 0; i < scenes->size(); ++i) {
    const int id = (*scenes)[i];
    const std::string dir = absl::StrFormat("%s/scene_%04d", job.out, id);
    if (sim::DatasetSceneComplete(dir)) {
      ++skipped;
    } else {
      if (absl::Status st = Annotate(WriteScene(job, id, dir), absl::StrCat("scene ", id));
          !st.ok()) {
        return Fail(st);
      }
      ++written;
    }
    progress.Update(static_cast<int>(i + 1));
  }
  std::cout << absl::StrFormat("ngf dataset: %d scenes written, %d already complete, %.1f s\n",
                               written, skipped, total.ElapsedSeconds());
  return 0;
}

}  // namespace ngf::cli
