// `ngf bench eval`: the GraspNet-protocol AP evaluator (eval::EvaluateGrasps)
// on a 10-object simulated scene, for 50, 200 and 500 input grasps: 80%
// random grasps near the objects (random rotation, t within 2 cm of a model
// point, random width/depth) and 20% antipodal grasps built from the meshes
// (closing along a surface normal across to the opposite surface, approach
// and depth chosen collision-free). Reports the median wall time of repeated calls (the scene
// set-up — contact surfaces, model and table points — is timed separately, once). Each set
// is evaluated with both contact models, mesh (exact) and graspnet (dex-net on SDFGen-grid
// SDFs, their computation timed as a set-up), and both APs are reported with the share of
// tested grasps whose µ agrees.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/eval/evaluator.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/grasp/gripper.h"
#include "ngf/sim/object_library.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::bench {
namespace {

grasp::Grasp RandomGrasp(const eval::EvalScene& scene, Rng* rng) {
  const eval::EvalObject& o = scene.objects()[rng->UniformInt(scene.num_objects())];
  const Vec3d p = o.points_W[rng->UniformInt(o.points_W.size())];
  Vec3d offset;
  do {
    offset = Vec3d(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(-1, 1));
  } while (offset.squaredNorm() > 1.0);
  grasp::Grasp g;
  g.score = rng->Uniform();
  g.width = rng->Uniform(0.01, 0.1);
  g.depth = rng->Uniform(0.01, 0.04);
  g.R = Quatd(rng->Normal(), rng->Normal(), rng->Normal(), rng->Normal())
            .normalized()
            .toRotationMatrix();
  g.t = p + 0.02 * offset;
  return g;
}

// Antipodal candidate on a random object: closing axis along −n at a surface
// sample, jaws across to where that line leaves the object (1 cm clearance
// each side); approach directions perpendicular to the closing axis (the most
// downward first) and depths 1–4 cm are tried until the gripper boxes are free
// of scene points with ≥ 10 points between the jaws. False when none fits.
bool AntipodalGrasp(const eval::EvalScene& scene, Rng* rng, grasp::Grasp* out) {
  const eval::EvalObject& o = scene.objects()[rng->UniformInt(scene.num_objects())];
  const std::vector<geometry::SurfaceSample> s = geometry::SampleSurface(o.mesh(), 1, rng);
  if (s.empty()) return false;
  const Vec3f dir = -s[0].normal;
  geometry::RayHits hits;
  const Vec3f origin = s[0].point + 1e-4f * dir;
  o.surface().scene().CastRays(absl::MakeConstSpan(&origin, 1), absl::MakeConstSpan(&dir, 1),
                               &hits);
  if (!hits.hit(0)) return false;
  const Vec3d p1 = o.T_W_O * s[0].point.cast<double>();
  const Vec3d p2 = o.T_W_O * (origin + hits.t[0] * dir).cast<double>();
  const double span = (p2 - p1).norm();
  if (span + 0.02 > grasp::kMaxGraspWidthM || span < 0.005) return false;
  const Vec3d y = (p2 - p1) / span;
  const Vec3d c = 0.5 * (p1 + p2);
  std::vector<Vec3d> nearby;
  for (const Vec3d& p : scene.scene_points_W()) {
    if ((p - c).squaredNorm() < 0.15 * 0.15) nearby.push_back(p);
  }
  // A basis (u, v) of the plane perpendicular to y, u the most downward.
  Vec3d u = Vec3d(0, 0, -1) + y.z() * y;
  u = u.norm() < 1e-3 ? y.unitOrthogonal() : u.normalized();
  const Vec3d v = y.cross(u);
  for (int a = 0; a < 12; ++a) {
    const double angle = (a % 2 == 0 ? 1 : -1) * ((a + 1) / 2) * (M_PI / 6);
    const Vec3d x = std::cos(angle) * u + std::sin(angle) * v;
    for (double depth : {0.01, 0.02, 0.03, 0.04}) {
      grasp::Grasp g;
      g.R.col(0) = x;
      g.R.col(1) = y;
      g.R.col(2) = x.cross(y);
      g.width = span + 0.02;
      g.depth = depth;
      g.t = c - depth * x;
      g.score = rng->Uniform(0.5, 1.0);
      if (!grasp::CheckGripperPoints(g, nearby).collides_or_empty()) {
        *out = g;
        return true;
      }
    }
  }
  return false;
}

grasp::GraspGroup MakeGrasps(const eval::EvalScene& scene, int n, uint64_t seed) {
  Rng rng(seed);
  grasp::GraspGroup group;
  const int good = n / 5;
  int attempts = 0;
  while (static_cast<int>(group.size()) < good && attempts++ < 100 * n) {
    grasp::Grasp g;
    if (AntipodalGrasp(scene, &rng, &g)) group.Add(g);
  }
  while (static_cast<int>(group.size()) < n) group.Add(RandomGrasp(scene, &rng));
  return group;
}

}  // namespace

absl::Status RunEvalBench(const BenchOptions& options, std::ostream& out) {
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<size_t>(threads));
  out << "eval: threads=" << threads << (options.quick ? " (quick)" : "") << std::endl;

  NGF_ASSIGN_OR_RETURN(std::shared_ptr<sim::ObjectLibrary> library,
                       sim::ObjectLibrary::Load(options.objects_dir));
  sim::SceneGeneratorConfig gen;
  gen.min_objects = gen.max_objects = 10;
  NGF_ASSIGN_OR_RETURN(const sim::SimScene sim_scene,
                       sim::GenerateScene(*library, 100, sim::ObjectSplit::kSeen, 0, gen));
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const sim::SimWorld> world,
                       sim::SimWorld::Create(library, sim_scene));
  // Load the meshes before timing the evaluation scene set-up.
  for (const sim::SceneObject& o : sim_scene.objects) {
    NGF_RETURN_IF_ERROR(library->Get(o.object_id).status());
  }
  Timer t_setup;
  NGF_ASSIGN_OR_RETURN(const eval::EvalScene scene, eval::EvalScene::FromSimWorld(*world));
  const double setup_s = t_setup.ElapsedSeconds();
  out << "eval: scene 100 with " << scene.num_objects() << " objects, " << scene.num_model_points()
      << " model points + " << scene.table_points_W().size() << " table points; set-up "
      << Fixed(setup_s, 3) << " s" << std::endl;
  // The same scene with SDFs (SDFGen's 100³ grid) for the graspnet contact model.
  eval::EvalSceneOptions sdf_options;
  sdf_options.sdf_loader = eval::ComputedSdfLoader();
  Timer t_sdf;
  NGF_ASSIGN_OR_RETURN(const eval::EvalScene sdf_scene,
                       eval::EvalScene::FromSimWorld(*world, sdf_options));
  const double sdf_setup_s = t_sdf.ElapsedSeconds();
  out << "eval: SDF set-up for the graspnet contact model " << Fixed(sdf_setup_s, 3) << " s"
      << std::endl;
  eval::EvalConfig graspnet_config;
  graspnet_config.contacts = eval::ContactModel::kGraspNet;

  const int reps = options.quick ? 5 : 21;
  std::vector<std::pair<std::string, std::string>> kv;
  for (int n : {50, 200, 500}) {
    const grasp::GraspGroup grasps = MakeGrasps(scene, n, 1000 + n);
    NGF_ASSIGN_OR_RETURN(eval::FrameEvaluation first, eval::EvaluateGrasps(scene, grasps));
    std::vector<double> times;
    for (int r = 0; r < reps; ++r) {
      Timer t;
      auto e = eval::EvaluateGrasps(scene, grasps);
      times.push_back(t.ElapsedSeconds());
      if (!e.ok()) return e.status();
    }
    const double median = Median(times);
    std::vector<double> sdf_times;
    eval::FrameEvaluation sdf_first;
    for (int r = 0; r < reps; ++r) {
      Timer t;
      NGF_ASSIGN_OR_RETURN(sdf_first, eval::EvaluateGrasps(sdf_scene, grasps, graspnet_config));
      sdf_times.push_back(t.ElapsedSeconds());
    }
    // Steps 1–5 are the same for both models, so the records pair up one to one.
    int tested = 0, same = 0;
    for (size_t k = 0; k < first.grasps.size() && k < sdf_first.grasps.size(); ++k) {
      if (first.grasps[k].collided || first.grasps[k].empty) continue;
      ++tested;
      same += first.grasps[k].friction == sdf_first.grasps[k].friction;
    }
    out << "eval: " << n << " grasps: " << Fixed(median * 1e3, 2) << " ms mesh contacts, "
        << Fixed(Median(sdf_times) * 1e3, 2) << " ms graspnet contacts (median of " << reps
        << "); after NMS " << first.counts.after_nms << ", evaluated " << first.counts.evaluated
        << ", collided " << first.counts.collided << ", empty " << first.counts.empty
        << ", force closure " << first.counts.force_closure << " / "
        << sdf_first.counts.force_closure << "; AP mesh " << Fixed(100 * first.ap, 2)
        << " graspnet " << Fixed(100 * sdf_first.ap, 2) << "; same mu on " << same << " of "
        << tested << " tested grasps" << std::endl;
    kv.emplace_back("grasps_" + std::to_string(n) + "_s", Fixed(median, 4));
    kv.emplace_back("grasps_" + std::to_string(n) + "_graspnet_s", Fixed(Median(sdf_times), 4));
    kv.emplace_back("ap_" + std::to_string(n) + "_mesh", Fixed(100 * first.ap, 2));
    kv.emplace_back("ap_" + std::to_string(n) + "_graspnet", Fixed(100 * sdf_first.ap, 2));
  }
  kv.emplace_back("setup_s", Fixed(setup_s, 3));
  kv.emplace_back("sdf_setup_s", Fixed(sdf_setup_s, 3));
  kv.emplace_back("threads", std::to_string(threads));
  PrintResult(out, "eval", kv);
  return absl::OkStatus();
}

}  // namespace ngf::bench
