// The baseline policies' per-plan state: the observed TSDF grid (close_loop) and the grasp
// search with a fixed approach (affordance).
#include "scene/plan_baselines.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>

#include "ngf/core/status.h"
#include "ngf/mapping/keyframes.h"

namespace ngf::scene::internal {

absl::StatusOr<planning::VoxelTsdf> BuildObservedTsdf(const mapping::Mapper& mapper,
                                                      float voxel_m) {
  const Bounds3f& box = mapper.field().bounds_W();
  planning::VoxelTsdf grid;
  grid.origin_W = box.min;
  grid.voxel_m = voxel_m;
  const Vec3f size = box.max - box.min;
  grid.dims = Vec3i(static_cast<int>(std::ceil(size.x() / voxel_m)),
                    static_cast<int>(std::ceil(size.y() / voxel_m)),
                    static_cast<int>(std::ceil(size.z() / voxel_m)));
  NGF_RETURN_IF_ERROR(grid.dims.minCoeff() > 0
                          ? absl::OkStatus()
                          : InvalidArgument("observed TSDF grid: voxel ", voxel_m, " m"));
  grid.value.assign(static_cast<size_t>(grid.dims.prod()), -1.0f);
  field::FoldedBranch local;
  const field::FoldedBranch* geometry = mapper.folded_geometry();
  if (geometry == nullptr) {
    local.Update(mapper.field(), field::kGeometryBranch);
    geometry = &local;
  }
  const mapping::ObservationCounter observed(mapper.keyframes(), mapper.config().truncation_m);
  const int nx = grid.dims.x();
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.dims.y() * grid.dims.z()), [&](const auto& r) {
    std::vector<Vec3f> pts(nx);
    std::vector<float> s(nx);
    for (int yz = r.begin(); yz != r.end(); ++yz) {
      const int y = yz % grid.dims.y(), z = yz / grid.dims.y();
      for (int x = 0; x < nx; ++x) pts[x] = grid.Center(x, y, z);
      geometry->Evaluate(pts, absl::MakeSpan(s));
      for (int x = 0; x < nx; ++x) {
        if (s[x] < -0.98f || s[x] >= 0.98f) continue;  // deep or far: stays −1
        if (observed.Count(pts[x].cast<double>()) == 0) continue;
        grid.value[grid.Index(x, y, z)] = s[x];
      }
    }
  });
  return grid;
}

absl::StatusOr<AffordanceScorer> AffordanceScorer::Create(
    std::shared_ptr<const TriangleMesh> mesh, std::shared_ptr<const geometry::RayScene> rays,
    float seed_threshold, int max_points) {
  AffordanceScorer s;
  grasp::GraspSeedConfig seeds;
  seeds.threshold = seed_threshold;
  seeds.max_seeds = max_points;
  NGF_ASSIGN_OR_RETURN(s.points_, grasp::SampleGraspSeeds(*mesh, seeds));
  if (s.points_.empty()) {  // nothing graspable yet: every vertex may be a target point
    seeds.threshold = 0;
    NGF_ASSIGN_OR_RETURN(s.points_, grasp::SampleGraspSeeds(*mesh, seeds));
  }
  grasp::GraspDetectorConfig config;
  // The template views within 15° of the fixed approach (about 3 of the 300).
  config.approach_cone_deg = 15.0;
  NGF_ASSIGN_OR_RETURN(std::unique_ptr<grasp::GraspDetector> detector,
                       grasp::GraspDetector::Create(std::move(mesh), config, std::move(rays)));
  s.detector_ = std::move(detector);
  return s;
}

double AffordanceScorer::Score(const SE3& T_W_C) const {
  // The seed's "normal" is the reverse approach, so the detector's cone is centred on the view.
  const Vec3f reverse_axis = (-T_W_C.R().col(2)).cast<float>();
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, points_.size(), 8), 0.0,
      [&](const auto& r, double best) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
          grasp::GraspSeed seed = points_[i];
          seed.normal_W = reverse_axis;
          grasp::Grasp g;
          if (detector_->DetectAtSeed(seed, &g)) best = std::max(best, double(g.score));
        }
        return best;
      },
      [](double a, double b) { return std::max(a, b); });
}

}  // namespace ngf::scene::internal
