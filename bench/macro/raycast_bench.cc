// `ngf bench raycast`: primary rays of a 1280x720 RealSense camera on a closed
// bumpy sphere of >= 1M triangles. Compares the coherent 8x8-tile stream path
// (RayScene::CastCamera) with the per-ray rtcIntersect1 baseline run over the
// same tiles and thread count (CastCameraPerRayParallel), and reports the
// serial per-ray reference (CastCameraReference) too.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/reference/ray_casts.h"

namespace ngf::bench {
namespace {

using geometry::RayHits;
using geometry::RayScene;

// 2 · 1024 · 512 = 1,048,576 triangles.
constexpr int kRings = 513;
constexpr int kSegments = 1024;
constexpr float kRadius = 1.0f;
// Camera distance from the centre: the sphere's silhouette (radius about
// 620 px at fx = 927) covers most of the 1280x720 image.
constexpr double kCameraDistance = 1.8;

// A unit sphere with smooth radial bumps (about ±6%); closed, outward-facing.
TriangleMesh BumpySphere() {
  TriangleMesh m = geometry::MakeSphere(Vec3f::Zero(), kRadius, kRings, kSegments);
  for (Vec3f& v : m.vertices) {
    const Vec3d d = v.cast<double>().normalized();
    const double theta = std::acos(std::clamp(d.z(), -1.0, 1.0));
    const double phi = std::atan2(d.y(), d.x());
    const double bump = 0.04 * std::sin(7 * theta) * std::sin(9 * phi) +
                        0.02 * std::sin(19 * theta + 1.0) * std::cos(23 * phi);
    v = (d * (kRadius * (1.0 + bump * std::sin(theta)))).cast<float>();
  }
  return m;
}

// Accumulates timings of one method.
class Timing {
 public:
  template <typename F>
  void Time(F&& f) {
    const double cpu0 = ProcessCpuSeconds();
    Timer t;
    f();
    wall_.push_back(t.ElapsedSeconds());
    cpu_ += ProcessCpuSeconds() - cpu0;
  }
  int reps() const { return static_cast<int>(wall_.size()); }
  double wall_s() const { return Median(wall_); }       // median wall-clock s per call
  double cpu_s() const { return cpu_ / wall_.size(); }  // mean process CPU s per call

 private:
  std::vector<double> wall_;
  double cpu_ = 0;
};

}  // namespace

absl::Status RunRaycastBench(const BenchOptions& options, std::ostream& out) {
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<size_t>(threads));
  out << "raycast: threads=" << threads << (options.quick ? " (quick)" : "") << std::endl;

  Timer t_mesh;
  auto mesh = std::make_shared<const TriangleMesh>(BumpySphere());
  out << "raycast: bumpy sphere " << mesh->num_faces() << " triangles, " << mesh->num_vertices()
      << " vertices (" << Fixed(t_mesh.ElapsedSeconds(), 2) << " s)" << std::endl;

  Timer t_build;
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const geometry::MeshShape> shape,
                       geometry::MeshShape::Create(mesh));
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const RayScene> scene,
                       RayScene::Build({{shape, SE3::Identity(), 0}}));
  const double build_s = t_build.ElapsedSeconds();
  out << "raycast: BVH build " << Fixed(build_s, 3) << " s" << std::endl;

  const CameraIntrinsics camera = CameraIntrinsics::RealSenseD435();
  const SE3 T_W_C = LookAt(Vec3d(0.3, -kCameraDistance, 0.4).normalized() * kCameraDistance,
                           Vec3d::Zero(), Vec3d::UnitZ());
  const double rays = static_cast<double>(camera.width) * camera.height;

  RayHits fast, per_ray, serial;
  // Warm-up (first touches of the BVH and of the output arrays, TBB workers).
  scene->CastCamera(camera, T_W_C, &fast);
  reference::CastCameraPerRayParallel(*scene, camera, T_W_C, &per_ray);
  serial = per_ray;  // first-touch the serial output outside its timing

  // Interleaved rounds, so that both sides of the ratio see the same machine
  // load (the development machine is shared).
  const int rounds = options.quick ? 4 : 12;
  const int fast_per_round = 3;
  const int serial_reps = options.quick ? 1 : 3;
  Timing fast_t, per_ray_t, serial_t;
  for (int r = 0; r < rounds; ++r) {
    for (int k = 0; k < fast_per_round; ++k) {
      fast_t.Time([&] { scene->CastCamera(camera, T_W_C, &fast); });
    }
    per_ray_t.Time([&] { reference::CastCameraPerRayParallel(*scene, camera, T_W_C, &per_ray); });
  }
  for (int r = 0; r < serial_reps; ++r) {
    serial_t.Time([&] { reference::CastCameraReference(*scene, camera, T_W_C, &serial); });
  }
  const double fast_s = fast_t.wall_s(), per_ray_s = per_ray_t.wall_s();
  const double serial_s = serial_t.wall_s();

  // The fast path must reproduce the reference (checked after the timings
  // are printed).
  size_t hits = 0, mismatches = 0;
  for (size_t i = 0; i < fast.size(); ++i) {
    hits += fast.hit(i);
    const bool same = fast.primitive_id[i] == serial.primitive_id[i] &&
                      fast.geometry_id[i] == serial.geometry_id[i] &&
                      (!fast.hit(i) || std::abs(fast.t[i] - serial.t[i]) <= 1e-5f);
    mismatches += !same;
  }

  const double mrays = rays / fast_s * 1e-6;
  const double per_ray_mrays = rays / per_ray_s * 1e-6;
  const double serial_mrays = rays / serial_s * 1e-6;
  // Rays per CPU-second: the throughput a fully available core would give,
  // useful on a shared machine where wall-clock figures depend on the load.
  const double cpu_mrays = rays / fast_t.cpu_s() * 1e-6;
  const double per_ray_cpu_mrays = rays / per_ray_t.cpu_s() * 1e-6;
  auto line = [&](const char* what, const Timing& t) {
    out << "raycast: " << what << Fixed(t.wall_s() * 1e3, 2) << " ms/frame  "
        << Fixed(rays / t.wall_s() * 1e-6, 1) << " Mrays/s  " << Fixed(rays / t.cpu_s() * 1e-6, 1)
        << " Mrays/cpu-s (median of " << t.reps() << ")" << std::endl;
  };
  line("coherent 8x8 streams  ", fast_t);
  line("per-ray, TBB tiles    ", per_ray_t);
  line("per-ray, serial       ", serial_t);
  if (mismatches > 0) {
    return Internal("raycast: CastCamera disagrees with CastCameraReference on ", mismatches,
                    " of ", fast.size(), " rays");
  }
  PrintResult(out, "raycast",
              {{"mrays_per_s", Fixed(mrays, 1)},
               {"reference_mrays_per_s", Fixed(per_ray_mrays, 1)},
               {"ratio_vs_reference", Fixed(mrays / per_ray_mrays, 2)},
               {"serial_reference_mrays_per_s", Fixed(serial_mrays, 1)},
               {"ratio_vs_serial", Fixed(mrays / serial_mrays, 2)},
               {"mrays_per_cpu_s", Fixed(cpu_mrays, 1)},
               {"reference_mrays_per_cpu_s", Fixed(per_ray_cpu_mrays, 1)},
               {"hit_rate", Fixed(static_cast<double>(hits) / rays, 3)},
               {"build_s", Fixed(build_s, 3)},
               {"triangles", std::to_string(mesh->num_faces())},
               {"width", std::to_string(camera.width)},
               {"height", std::to_string(camera.height)},
               {"threads", std::to_string(threads)}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
