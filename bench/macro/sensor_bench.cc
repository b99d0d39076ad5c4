// ngf bench sensor: scene generation time and one 1280x720 RGB-D frame of a
// 10-object scene (noise on), on the configured number of threads.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <memory>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::bench {
namespace {}  // namespace

absl::Status RunSensorBench(const BenchOptions& options, std::ostream& out) {
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  // Cold: a fresh library, so the time includes reading the scene's meshes and
  // building their BVHs.
  double cold_s = 0;
  {
    NGF_ASSIGN_OR_RETURN(auto fresh, sim::ObjectLibrary::Load(options.objects_dir));
    Timer t;
    NGF_RETURN_IF_ERROR(sim::GenerateScene(*fresh, 100, 0).status());
    cold_s = t.ElapsedSeconds();
  }
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  // Load every mesh first so generation times exclude PLY reading and BVH builds
  // (done once per process for the whole library).
  Timer load;
  for (int id = 0; id < library->size(); ++id) NGF_RETURN_IF_ERROR(library->Get(id).status());
  const double load_s = load.ElapsedSeconds();
  out << "loaded " << library->size() << " objects in " << Fixed(load_s, 2) << " s\n";

  const int num_scenes = options.quick ? 5 : 20;
  std::vector<double> gen_s;
  for (int i = 0; i < num_scenes; ++i) {
    Timer t;
    NGF_ASSIGN_OR_RETURN(auto scene, sim::GenerateScene(*library, 100 + i, 0));
    gen_s.push_back(t.ElapsedSeconds());
    out << "scene " << scene.scene_id << ": " << scene.objects.size() << " objects in "
        << Fixed(gen_s.back(), 3) << " s\n";
  }

  sim::SceneGeneratorConfig ten;
  ten.min_objects = ten.max_objects = 10;
  NGF_ASSIGN_OR_RETURN(auto scene10,
                       sim::GenerateScene(*library, 100, sim::ObjectSplit::kSeen, 0, ten));
  NGF_ASSIGN_OR_RETURN(auto world, sim::SimWorld::Create(library, scene10));
  NGF_ASSIGN_OR_RETURN(auto space, sim::PerceptionSpace::Create());
  const sim::RgbdSensor sensor;  // 1280x720, noise on
  const int frames = options.quick ? 10 : 40;
  std::vector<double> frame_ms;
  for (int i = -2; i < frames; ++i) {  // two warm-up frames
    const int view = (i < 0 ? 0 : i * 37) % space.size();
    Timer t;
    NGF_ASSIGN_OR_RETURN(auto frame, sensor.Render(*world, space.pose(view), view));
    if (i >= 0) frame_ms.push_back(t.ElapsedMs());
  }
  out << "frame: " << scene10.objects.size() << "-object scene, 1280x720, " << frames << " views\n";
  PrintResult(out, "sensor",
              {{"frame_ms_median", Fixed(Median(frame_ms), 1)},
               {"frame_ms_max", Fixed(*std::max_element(frame_ms.begin(), frame_ms.end()), 1)},
               {"scene_objects", std::to_string(scene10.objects.size())},
               {"threads", std::to_string(threads)}});
  PrintResult(out, "scene_generation",
              {{"seconds_median", Fixed(Median(gen_s), 3)},
               {"seconds_max", Fixed(*std::max_element(gen_s.begin(), gen_s.end()), 3)},
               {"scenes", std::to_string(num_scenes)},
               {"cold_seconds", Fixed(cold_s, 3)},
               {"library_load_s", Fixed(load_s, 2)},
               {"threads", std::to_string(threads)}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
