// ngf bench labels: object grasp labels (per object, computed fresh, not from
// the cache) and the scene collision labels of a test-seen scene.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/grasp/grasp_labels.h"
#include "ngf/sim/object_library.h"
#include "ngf/sim/scene_generator.h"

namespace ngf::bench {

absl::Status RunLabelsBench(const BenchOptions& options, std::ostream& out) {
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  grasp::GraspLabelParams params;
  if (options.quick) params.max_points = 100;
  // The objects of test-seen scene 100 (the scene benchmarked below).
  NGF_ASSIGN_OR_RETURN(auto scene, sim::GenerateScene(*library, 100, 0));
  std::vector<grasp::PosedLabels> posed;
  std::vector<double> object_s;
  for (const auto& so : scene.objects) {
    NGF_ASSIGN_OR_RETURN(auto obj, library->Get(so.object_id));
    Timer t;
    NGF_ASSIGN_OR_RETURN(auto labels, grasp::ComputeObjectGraspLabels(*obj->mesh, params));
    object_s.push_back(t.ElapsedSeconds());
    out << "object " << obj->info.name << ": " << labels.num_points() << " points, "
        << Fixed(object_s.back(), 2) << " s\n";
    posed.push_back(
        {std::make_shared<const grasp::ObjectGraspLabels>(std::move(labels)), so.T_W_O});
  }
  Timer t;
  const grasp::SceneCollisionLabels collisions =
      grasp::ComputeSceneCollisionLabels(posed, params.approach_corridor_m);
  const double scene_s = t.ElapsedSeconds();
  std::sort(object_s.begin(), object_s.end());
  PrintResult(out, "labels",
              {{"object_s_median", Fixed(object_s[object_s.size() / 2], 2)},
               {"object_s_max", Fixed(object_s.back(), 2)},
               {"max_points", std::to_string(params.max_points)},
               {"scene_collision_s", Fixed(scene_s, 2)},
               {"scene_objects", std::to_string(posed.size())},
               {"threads", std::to_string(threads)}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
