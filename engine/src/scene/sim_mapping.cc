#include "ngf/scene/sim_mapping.h"

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"

namespace ngf::scene {

absl::StatusOr<SimMappingResult> MapSimViews(const sim::SimWorld& world,
                                             const sim::PerceptionSpace& space,
                                             const std::vector<int>& views,
                                             const sim::SceneGroundTruth* ground_truth,
                                             const SimMappingOptions& options, Scene* scene) {
  SimMappingResult result;
  const sim::RgbdSensor sensor(options.sensor);
  Timer map_timer;
  for (size_t step = 0; step < views.size(); ++step) {
    const int v = views[step];
    NGF_ASSIGN_OR_RETURN(const SE3 pose, space.Pose(v));
    NGF_ASSIGN_OR_RETURN(RgbdFrame frame, sensor.Render(world, pose, static_cast<uint64_t>(v)));
    auto st = scene->Observe(frame);
    if (!st.ok()) return Annotate(st.status(), absl::StrCat("observing view ", v));
    if (options.on_view) options.on_view(static_cast<int>(step), v, *st);
    result.stats.push_back(*st);
  }
  result.map_s = map_timer.ElapsedSeconds();
  if (!options.evaluate) return result;

  Timer eval_timer;
  sim::SensorConfig truth_cfg = options.sensor;
  NGF_ASSIGN_OR_RETURN(truth_cfg.intrinsics,
                       CameraIntrinsics::RealSenseD435().Downsampled(options.eval_downsample));
  truth_cfg.noise = false;
  const sim::RgbdSensor truth_sensor(truth_cfg);
  for (int v : views) {
    const SE3& pose = space.pose(v);
    NGF_ASSIGN_OR_RETURN(RgbdFrame truth, truth_sensor.Render(world, pose, 0));
    FloatImage target;
    if (ground_truth != nullptr) {
      NGF_ASSIGN_OR_RETURN(sim::PixelGraspness pg, ground_truth->RenderPixelGraspness(truth));
      target = std::move(pg.normalized);
    }
    NGF_ASSIGN_OR_RETURN(mapping::RenderedView r, scene->Render(truth_cfg.intrinsics, pose, 1));
    NGF_ASSIGN_OR_RETURN(eval::ViewQuality q, eval::CompareView(r, truth, target));
    result.views.Add(q);
    result.renders.push_back(std::move(r));
    result.truths.push_back(std::move(truth));
  }
  if (options.mesh_samples > 0) {
    const std::shared_ptr<const TriangleMesh> mesh = scene->mesh();
    if (mesh != nullptr && mesh->num_faces() > 0) {
      Rng rng(options.seed);
      std::vector<eval::ObservingCamera> cameras;
      for (int v : views) cameras.push_back({options.sensor.intrinsics, space.pose(v)});
      NGF_ASSIGN_OR_RETURN(result.mesh,
                           eval::CompareMeshes(*mesh, world.ray_scene(), world.SceneMesh(false),
                                               options.mesh_samples, &rng, cameras));
    }
  }
  result.eval_s = eval_timer.ElapsedSeconds();
  return result;
}

}  // namespace ngf::scene
