#include "ngf/grasp/grasp_detector.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <utility>

#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/geometry/point_index.h"
#include "ngf/grasp/antipodal.h"
#include "ngf/grasp/approach_views.h"
#include "ngf/grasp/gripper.h"

namespace ngf::grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kIndexCellM = 0.02f;
constexpr uint64_t kCollisionSampleSeed = 0x6e67662d67726173ull;

// One antipodal candidate of a seed, before the collision check.
struct Candidate {
  float score = 0;
  float width = 0;
  int16_t view = 0;
  int8_t angle = 0;
  int8_t depth = 0;
  float mu = 0;  // required friction of the contacts
};

// The gripper volume of the collision check in the gripper frame G: fingers, palm and the
// approach corridor behind the palm (gripper.h extents).
struct GripperVolume {
  double half_inner, half_outer;  // |y| from the centre to the fingers' inner and outer faces
  double finger_x0, depth;        // fingers span finger_x0 < x < depth
  double palm_x0;                 // palm spans palm_x0 < x < finger_x0
  double corridor_x0;             // corridor spans corridor_x0 < x < palm_x0
  double half_height;

  GripperVolume(double width, double grasp_depth, double corridor_m)
      : half_inner(0.5 * width),
        half_outer(0.5 * width + kFingerWidthM),
        finger_x0(-kGripperDepthBaseM),
        depth(grasp_depth),
        palm_x0(-kGripperDepthBaseM - kPalmThicknessM),
        corridor_x0(palm_x0 - corridor_m),
        half_height(0.5 * kGripperHeightM) {}

  bool Contains(const Vec3d& q) const {
    if (std::abs(q.z()) >= half_height || q.x() >= depth || q.x() <= corridor_x0) return false;
    const double ay = std::abs(q.y());
    if (q.x() > finger_x0) return ay > half_inner && ay < half_outer;  // a finger
    return ay < half_outer;                                            // palm or corridor
  }

  // Lowest z in W of the volume's bounding box placed at (R, t).
  double LowestZ(const Mat3d& R, const Vec3d& t) const {
    double z = t.z();
    z += std::min(R(2, 0) * corridor_x0, R(2, 0) * depth);
    z -= std::abs(R(2, 1)) * half_outer;
    z -= std::abs(R(2, 2)) * half_height;
    return z;
  }
};

}  // namespace

struct GraspDetector::Impl {
  std::shared_ptr<const TriangleMesh> mesh;
  std::shared_ptr<const ContactSurface> surface;
  std::unique_ptr<geometry::PointIndex> collision_points;
  std::vector<Vec3f> views;  // template views, float
  double cos_cone = 0;
  double query_radius = 0;  // covers every gripper volume placed at a seed

  // The first of `cands` (best first) that does not collide; false when all do. `checks`
  // counts the candidates checked.
  bool FirstCollisionFree(const std::vector<Candidate>& cands, const GraspSeed& seed,
                          const GraspDetectorConfig& c, Grasp* grasp, long* checks) const;
};

absl::Status GraspDetectorConfig::Validate() const {
  auto in = [](double x, double lo, double hi) { return std::isfinite(x) && x >= lo && x <= hi; };
  if (!in(approach_cone_deg, 0, 90)) {
    return InvalidArgument("GraspDetectorConfig.approach_cone_deg=", approach_cone_deg,
                           ": must be in [0, 90]");
  }
  if (!in(max_width_m, 1e-3, 1)) {
    return InvalidArgument("GraspDetectorConfig.max_width_m=", max_width_m,
                           ": must be in [0.001, 1]");
  }
  if (!in(width_margin_m, 0, max_width_m)) {
    return InvalidArgument("GraspDetectorConfig.width_margin_m=", width_margin_m,
                           ": must be in [0, max_width_m]");
  }
  if (!in(max_friction, 1e-3, 100)) {
    return InvalidArgument("GraspDetectorConfig.max_friction=", max_friction,
                           ": must be in [0.001, 100]");
  }
  if (!in(graspness_weight, 0, 1)) {
    return InvalidArgument("GraspDetectorConfig.graspness_weight=", graspness_weight,
                           ": must be in [0, 1]");
  }
  if (!in(collision_spacing_m, 5e-4, 0.05)) {
    return InvalidArgument("GraspDetectorConfig.collision_spacing_m=", collision_spacing_m,
                           ": must be in [0.0005, 0.05]");
  }
  if (!in(approach_corridor_m, 0, 0.5)) {
    return InvalidArgument("GraspDetectorConfig.approach_corridor_m=", approach_corridor_m,
                           ": must be in [0, 0.5]");
  }
  if (!in(robust_offset_m, 0, 0.5 * kGripperHeightM)) {
    return InvalidArgument("GraspDetectorConfig.robust_offset_m=", robust_offset_m,
                           ": must be in [0, ", 0.5 * kGripperHeightM,
                           "] (half the finger height)");
  }
  if (!in(table_clearance_m, -0.1, 0.1)) {
    return InvalidArgument("GraspDetectorConfig.table_clearance_m=", table_clearance_m,
                           ": must be in [-0.1, 0.1]");
  }
  if (coarse_depth_index < -1 || coarse_depth_index >= kNumGraspDepths) {
    return InvalidArgument("GraspDetectorConfig.coarse_depth_index=", coarse_depth_index,
                           ": must be in [-1, ", kNumGraspDepths - 1, "] (-1: every depth)");
  }
  if (refine_pairs < 1 || refine_pairs > kNumApproachViews * kNumInPlaneAngles) {
    return InvalidArgument("GraspDetectorConfig.refine_pairs=", refine_pairs, ": must be in [1, ",
                           kNumApproachViews * kNumInPlaneAngles, "]");
  }
  if (max_collision_checks < 1 || max_collision_checks > kNumGraspsPerPoint) {
    return InvalidArgument("GraspDetectorConfig.max_collision_checks=", max_collision_checks,
                           ": must be in [1, ", kNumGraspsPerPoint, "]");
  }
  if (!in(nms.translation_thresh_m, 0, 1) || !in(nms.rotation_thresh_rad, 0, kPi)) {
    return InvalidArgument(
        "GraspDetectorConfig.nms: translation_thresh_m=", nms.translation_thresh_m,
        " rotation_thresh_rad=", nms.rotation_thresh_rad, ": must be in [0, 1] and [0, pi]");
  }
  return absl::OkStatus();
}

GraspDetector::GraspDetector(const GraspDetectorConfig& config, std::unique_ptr<Impl> impl)
    : config_(config), impl_(std::move(impl)) {}

GraspDetector::~GraspDetector() = default;

absl::StatusOr<std::unique_ptr<GraspDetector>> GraspDetector::Create(
    std::shared_ptr<const TriangleMesh> mesh_W, const GraspDetectorConfig& config,
    std::shared_ptr<const geometry::RayScene> rays) {
  NGF_RETURN_IF_ERROR(config.Validate());
  if (mesh_W == nullptr || mesh_W->num_faces() == 0) {
    return InvalidArgument("GraspDetector: the mesh is empty");
  }
  auto impl = std::make_unique<Impl>();
  impl->mesh = mesh_W;
  NGF_ASSIGN_OR_RETURN(impl->surface, ContactSurface::Create(mesh_W, std::move(rays)));
  // Collision points: area-uniform samples, the table's (near z = 0) left to the analytic check.
  const double area = geometry::SurfaceArea(*mesh_W);
  const size_t n = static_cast<size_t>(
      std::min(2e7, std::ceil(area / (config.collision_spacing_m * config.collision_spacing_m))));
  Rng rng(kCollisionSampleSeed);
  std::vector<Vec3f> points;
  points.reserve(n);
  for (const geometry::SurfaceSample& s : geometry::SampleSurface(*mesh_W, n, &rng)) {
    if (s.point.z() > config.table_clearance_m) points.push_back(s.point);
  }
  impl->collision_points = std::make_unique<geometry::PointIndex>(std::move(points), kIndexCellM);
  for (const Vec3d& v : TemplateViews()) impl->views.push_back(v.cast<float>());
  impl->cos_cone = std::cos(config.approach_cone_deg * kPi / 180.0);
  const GripperVolume widest(config.max_width_m, GraspDepth(kNumGraspDepths - 1),
                             config.approach_corridor_m);
  impl->query_radius = std::sqrt(std::pow(std::max(-widest.corridor_x0, widest.depth), 2) +
                                 std::pow(widest.half_outer, 2) + std::pow(widest.half_height, 2)) +
                       1e-3;
  return std::unique_ptr<GraspDetector>(new GraspDetector(config, std::move(impl)));
}

size_t GraspDetector::num_collision_points() const { return impl_->collision_points->size(); }

namespace {

// One (view, angle, depth) combination of the label grid.
struct GridIndex {
  int16_t view;
  int8_t angle, depth;
};

// Step 3 of the header: q · ((1 − w) + w · g), q = 1 − µ*/max_friction, g the seed's graspness.
float CandidateScore(double mu, const GraspSeed& seed, const GraspDetectorConfig& c) {
  const double g = std::clamp(static_cast<double>(seed.graspness), 0.0, 1.0);
  return static_cast<float>((1.0 - mu / c.max_friction) *
                            ((1.0 - c.graspness_weight) + c.graspness_weight * g));
}

// Closes the jaws of `grid` at the seed and keeps the antipodal ones (contacts found, width and
// friction within the limits), scored; appended to `out`.
void EvaluateGrid(const GraspSeed& seed, const GraspDetectorConfig& c,
                  const std::vector<Vec3f>& views, const ContactSurface& surface,
                  const std::vector<GridIndex>& grid, std::vector<Candidate>* out) {
  const size_t count = grid.size();
  std::vector<Vec3f> centers(count), axes(count);
  const std::vector<float> openings(count, static_cast<float>(c.max_width_m));
  const Vec3d p = seed.point_W.cast<double>();
  for (size_t k = 0; k < count; ++k) {
    const Mat3d R =
        ViewpointToMatrix(-views[grid[k].view].cast<double>(), InPlaneAngle(grid[k].angle));
    centers[k] = (p + GraspDepth(grid[k].depth) * R.col(0)).cast<float>();
    axes[k] = R.col(1).cast<float>();
  }
  std::vector<JawContacts> contacts;
  surface.CloseJaws(centers, axes, openings, &contacts, c.smooth_contact_normals);
  for (size_t k = 0; k < count; ++k) {
    if (!contacts[k].found) continue;
    const double width = contacts[k].width() + c.width_margin_m;
    if (width > c.max_width_m) continue;
    const double mu = RequiredFriction(contacts[k]);
    if (!(mu <= c.max_friction)) continue;
    Candidate cand;
    cand.mu = static_cast<float>(mu);
    cand.score = CandidateScore(mu, seed, c);
    cand.width = static_cast<float>(width);
    cand.view = grid[k].view;
    cand.angle = grid[k].angle;
    cand.depth = grid[k].depth;
    out->push_back(cand);
  }
}

// Best first; ties by grid order (view, angle, depth), so that results are deterministic.
bool Better(const Candidate& x, const Candidate& y) {
  if (x.score != y.score) return x.score > y.score;
  return std::tie(x.view, x.angle, x.depth) < std::tie(y.view, y.angle, y.depth);
}

// Re-scores `cands` with the worst friction over the closing line and two lines robust_offset_m
// above and below it along the gripper's height axis (a finger pad, not a line), drops those
// above max_friction, and re-sorts.
void RescoreRobustly(const GraspSeed& seed, const GraspDetectorConfig& c,
                     const std::vector<Vec3f>& views, const ContactSurface& surface,
                     std::vector<Candidate>* cands) {
  const size_t n = cands->size();
  std::vector<Vec3f> centers(2 * n), axes(2 * n);
  const std::vector<float> openings(2 * n, static_cast<float>(c.max_width_m));
  const Vec3d p = seed.point_W.cast<double>();
  for (size_t i = 0; i < n; ++i) {
    const Candidate& k = (*cands)[i];
    const Mat3d R = ViewpointToMatrix(-views[k.view].cast<double>(), InPlaneAngle(k.angle));
    const Vec3d center = p + GraspDepth(k.depth) * R.col(0);
    for (int s = 0; s < 2; ++s) {
      centers[2 * i + s] = (center + (s ? 1.0 : -1.0) * c.robust_offset_m * R.col(2)).cast<float>();
      axes[2 * i + s] = R.col(1).cast<float>();
    }
  }
  std::vector<JawContacts> contacts;
  surface.CloseJaws(centers, axes, openings, &contacts, c.smooth_contact_normals);
  std::vector<Candidate> kept;
  for (size_t i = 0; i < n; ++i) {
    Candidate k = (*cands)[i];
    double mu = k.mu;
    for (int s = 0; s < 2; ++s) {
      if (contacts[2 * i + s].found) mu = std::max(mu, RequiredFriction(contacts[2 * i + s]));
    }
    if (!(mu <= c.max_friction)) continue;
    k.mu = static_cast<float>(mu);
    k.score = CandidateScore(mu, seed, c);
    kept.push_back(k);
  }
  std::sort(kept.begin(), kept.end(), Better);
  *cands = std::move(kept);
}

// The seed's antipodal candidates, best first, at most max_collision_checks: the coarse pass at
// one depth over every (view in the cone, angle), then the other depths of the best
// refine_pairs (view, angle) pairs (or every depth of every pair when coarse_depth_index < 0).
std::vector<Candidate> AntipodalCandidates(const GraspSeed& seed, const GraspDetectorConfig& c,
                                           const std::vector<Vec3f>& views, double cos_cone,
                                           const ContactSurface& surface, long* evaluated,
                                           long* antipodal = nullptr) {
  Vec3f n = seed.normal_W;
  if (!(n.squaredNorm() > 0.5f)) n = Vec3f::UnitZ();  // no normal: approach from above
  std::vector<GridIndex> grid;
  for (int v = 0; v < static_cast<int>(views.size()); ++v) {
    if (views[v].dot(n) < cos_cone) continue;
    for (int a = 0; a < kNumInPlaneAngles; ++a) {
      for (int d = 0; d < kNumGraspDepths; ++d) {
        if (c.coarse_depth_index < 0 || d == c.coarse_depth_index) {
          grid.push_back({static_cast<int16_t>(v), static_cast<int8_t>(a), static_cast<int8_t>(d)});
        }
      }
    }
  }
  std::vector<Candidate> out;
  EvaluateGrid(seed, c, views, surface, grid, &out);
  *evaluated = static_cast<long>(grid.size());
  if (c.coarse_depth_index >= 0 && !out.empty()) {
    const size_t pairs = std::min<size_t>(out.size(), c.refine_pairs);
    std::partial_sort(out.begin(), out.begin() + pairs, out.end(), Better);
    grid.clear();
    for (size_t i = 0; i < pairs; ++i) {
      for (int d = 0; d < kNumGraspDepths; ++d) {
        if (d != c.coarse_depth_index) {
          grid.push_back({out[i].view, out[i].angle, static_cast<int8_t>(d)});
        }
      }
    }
    EvaluateGrid(seed, c, views, surface, grid, &out);
    *evaluated += static_cast<long>(grid.size());
  }
  if (antipodal != nullptr) *antipodal = static_cast<long>(out.size());
  const size_t keep = std::min<size_t>(out.size(), c.max_collision_checks);
  std::partial_sort(out.begin(), out.begin() + keep, out.end(), Better);
  out.resize(keep);
  if (c.robust_offset_m > 0) RescoreRobustly(seed, c, views, surface, &out);
  return out;
}

Grasp ToGrasp(const Candidate& cand, const GraspSeed& seed, const std::vector<Vec3f>& views) {
  Grasp g;
  g.score = cand.score;
  g.width = cand.width;
  g.height = kDefaultGraspHeightM;
  g.depth = GraspDepth(cand.depth);
  g.R = ViewpointToMatrix(-views[cand.view].cast<double>(), InPlaneAngle(cand.angle));
  g.t = seed.point_W.cast<double>();
  g.object_id = -1;
  return g;
}

bool CollidesWith(const Grasp& g, const GripperVolume& vol, absl::Span<const uint32_t> nearby,
                  const std::vector<Vec3f>& points, double table_clearance_m) {
  if (vol.LowestZ(g.R, g.t) < table_clearance_m) return true;
  const Mat3d Rt = g.R.transpose();
  for (uint32_t i : nearby) {
    if (vol.Contains(Rt * (points[i].cast<double>() - g.t))) return true;
  }
  return false;
}

}  // namespace

bool GraspDetector::Collides(const Grasp& grasp) const {
  const GripperVolume vol(grasp.width, grasp.depth, config_.approach_corridor_m);
  std::vector<uint32_t> nearby;
  const double reach = std::sqrt(std::pow(std::max(-vol.corridor_x0, vol.depth), 2) +
                                 std::pow(vol.half_outer, 2) + std::pow(vol.half_height, 2));
  impl_->collision_points->WithinRadius(grasp.t.cast<float>(), static_cast<float>(reach) + 1e-3f,
                                        &nearby);
  return CollidesWith(grasp, vol, nearby, impl_->collision_points->points(),
                      config_.table_clearance_m);
}

bool GraspDetector::Impl::FirstCollisionFree(const std::vector<Candidate>& cands,
                                             const GraspSeed& seed, const GraspDetectorConfig& c,
                                             Grasp* grasp, long* checks) const {
  if (cands.empty()) return false;
  std::vector<uint32_t> nearby;
  collision_points->WithinRadius(seed.point_W, static_cast<float>(query_radius), &nearby);
  for (const Candidate& cand : cands) {
    ++*checks;
    const Grasp g = ToGrasp(cand, seed, views);
    const GripperVolume vol(g.width, g.depth, c.approach_corridor_m);
    if (!CollidesWith(g, vol, nearby, collision_points->points(), c.table_clearance_m)) {
      *grasp = g;
      return true;
    }
  }
  return false;
}

bool GraspDetector::DetectAtSeed(const GraspSeed& seed, Grasp* grasp) const {
  long evaluated = 0, checks = 0;
  const std::vector<Candidate> cands = AntipodalCandidates(
      seed, config_, impl_->views, impl_->cos_cone, *impl_->surface, &evaluated);
  return impl_->FirstCollisionFree(cands, seed, config_, grasp, &checks);
}

GraspGroup GraspDetector::Detect(absl::Span<const GraspSeed> seeds, DetectStats* stats) const {
  Timer total;
  DetectStats s;
  s.seeds = static_cast<int>(seeds.size());
  // Stage 1: antipodal candidates per seed.
  Timer stage;
  std::vector<std::vector<Candidate>> cands(seeds.size());
  std::atomic<long> evaluated{0}, antipodal{0}, checks{0};
  tbb::parallel_for(size_t{0}, seeds.size(), [&](size_t i) {
    long n = 0, passed = 0;
    cands[i] = AntipodalCandidates(seeds[i], config_, impl_->views, impl_->cos_cone,
                                   *impl_->surface, &n, &passed);
    evaluated += n;
    antipodal += passed;
  });
  s.candidates_ms = stage.ElapsedMs();
  // Stage 2: the best collision-free candidate per seed.
  stage.Reset();
  std::vector<Grasp> best(seeds.size());
  std::vector<uint8_t> found(seeds.size(), 0);
  tbb::parallel_for(size_t{0}, seeds.size(), [&](size_t i) {
    long n = 0;
    found[i] = impl_->FirstCollisionFree(cands[i], seeds[i], config_, &best[i], &n);
    checks += n;
  });
  s.collision_ms = stage.ElapsedMs();
  GraspGroup grasps;
  for (size_t i = 0; i < seeds.size(); ++i) {
    if (found[i]) grasps.Add(best[i]);
  }
  s.grasps_before_nms = static_cast<int>(grasps.size());
  // Stage 3: pose NMS.
  stage.Reset();
  if (config_.apply_nms) {
    grasps = PoseNms(grasps, config_.nms);
  } else {
    grasps.SortByScore();
  }
  s.nms_ms = stage.ElapsedMs();
  s.candidates = evaluated;
  s.antipodal = antipodal;
  s.collision_checks = checks;
  s.grasps = static_cast<int>(grasps.size());
  s.total_ms = total.ElapsedMs();
  if (stats != nullptr) *stats = s;
  return grasps;
}

absl::Status DetectionConfig::Validate() const {
  NGF_RETURN_IF_ERROR(seeds.Validate());
  return detector.Validate();
}

absl::StatusOr<GraspGroup> DetectGrasps(std::shared_ptr<const TriangleMesh> mesh_W,
                                        const DetectionConfig& config, DetectionStats* stats,
                                        std::shared_ptr<const geometry::RayScene> rays) {
  Timer total;
  DetectionStats s;
  NGF_RETURN_IF_ERROR(config.Validate());
  if (mesh_W == nullptr) return InvalidArgument("DetectGrasps: no mesh");
  Timer stage;
  NGF_ASSIGN_OR_RETURN(const std::vector<GraspSeed> seeds, SampleGraspSeeds(*mesh_W, config.seeds));
  s.seeds_ms = stage.ElapsedMs();
  GraspGroup grasps;
  if (!seeds.empty()) {
    stage.Reset();
    NGF_ASSIGN_OR_RETURN(
        const std::unique_ptr<GraspDetector> detector,
        GraspDetector::Create(std::move(mesh_W), config.detector, std::move(rays)));
    s.build_ms = stage.ElapsedMs();
    grasps = detector->Detect(seeds, &s.detect);
  }
  s.total_ms = total.ElapsedMs();
  if (stats != nullptr) *stats = s;
  return grasps;
}

}  // namespace ngf::grasp
