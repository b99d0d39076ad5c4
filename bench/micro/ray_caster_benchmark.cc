// Micro-benchmarks of the Embree ray caster: camera rays through the coherent
// tile path vs the per-ray baselines, arbitrary ray batches, occlusion and
// closest points, on a bumpy sphere of 131k triangles.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/reference/ray_casts.h"

namespace ngf::geometry {
namespace {

const RayScene& Scene() {
  static const std::shared_ptr<const RayScene> scene = [] {
    TriangleMesh m = MakeSphere(Vec3f::Zero(), 1.0f, 257, 256);  // 131,072 triangles
    for (Vec3f& v : m.vertices) {
      const Vec3d d = v.cast<double>().normalized();
      const double theta = std::acos(std::clamp(d.z(), -1.0, 1.0));
      const double phi = std::atan2(d.y(), d.x());
      v = (d * (1.0 + 0.05 * std::sin(7 * theta) * std::sin(9 * phi) * std::sin(theta)))
              .cast<float>();
    }
    auto s = RayScene::FromMesh(std::make_shared<const TriangleMesh>(std::move(m)));
    if (!s.ok()) std::abort();
    return *s;
  }();
  return *scene;
}

CameraIntrinsics Camera(int width) {
  const CameraIntrinsics d435 = CameraIntrinsics::RealSenseD435();
  return *d435.Downsampled(d435.width / width);
}

SE3 CameraPose() { return LookAt(Vec3d(0.3, -1.8, 0.4).normalized() * 1.8, Vec3d::Zero()); }

template <typename Cast>
void RunCamera(benchmark::State& state, Cast cast) {
  const RayScene& scene = Scene();
  const CameraIntrinsics camera = Camera(static_cast<int>(state.range(0)));
  const SE3 T_W_C = CameraPose();
  RayHits hits;
  for (auto _ : state) {
    cast(scene, camera, T_W_C, &hits);
    benchmark::DoNotOptimize(hits.t.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(hits.size()));
  state.counters["Mrays/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * hits.size() * 1e-6, benchmark::Counter::kIsRate);
}

void BM_CastCamera(benchmark::State& state) {
  RunCamera(state, [](const RayScene& s, const CameraIntrinsics& k, const SE3& T, RayHits* h) {
    s.CastCamera(k, T, h);
  });
}
// The same mesh as a posed instance (two-level traversal, normals rotated).
void BM_CastCameraInstanced(benchmark::State& state) {
  static const std::shared_ptr<const RayScene> scene = [] {
    const SE3 T_W_O(Quatd(Eigen::AngleAxisd(0.5, Vec3d::UnitZ())), Vec3d(0.01, 0.02, 0.03));
    auto s = RayScene::Build({{Scene().instances()[0].shape, T_W_O, 5},
                              {Scene().instances()[0].shape, SE3::Translation(Vec3d(9, 0, 0)), 6}});
    if (!s.ok()) std::abort();
    return *s;
  }();
  const CameraIntrinsics camera = Camera(static_cast<int>(state.range(0)));
  const SE3 T_W_C = CameraPose();
  RayHits hits;
  for (auto _ : state) {
    scene->CastCamera(camera, T_W_C, &hits);
    benchmark::DoNotOptimize(hits.t.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(hits.size()));
}
BENCHMARK(BM_CastCameraInstanced)->Arg(640)->UseRealTime()->Unit(benchmark::kMillisecond);
void BM_CastCameraPerRayParallel(benchmark::State& state) {
  RunCamera(state, [](const RayScene& s, const CameraIntrinsics& k, const SE3& T, RayHits* h) {
    reference::CastCameraPerRayParallel(s, k, T, h);
  });
}
void BM_CastCameraReference(benchmark::State& state) {
  RunCamera(state, [](const RayScene& s, const CameraIntrinsics& k, const SE3& T, RayHits* h) {
    reference::CastCameraReference(s, k, T, h);
  });
}
BENCHMARK(BM_CastCamera)
    ->Arg(320)
    ->Arg(640)
    ->Arg(1280)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CastCameraPerRayParallel)
    ->Arg(320)
    ->Arg(1280)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CastCameraReference)
    ->Arg(320)
    ->Arg(1280)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

struct RandomRays {
  std::vector<Vec3f> origins, directions;
  explicit RandomRays(size_t n) {
    Rng rng(1);
    for (size_t i = 0; i < n; ++i) {
      const Vec3f o(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-3, 3));
      const Vec3f target(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
      origins.push_back(o);
      directions.push_back((target - o).normalized());
    }
  }
};

void BM_CastRays(benchmark::State& state) {
  const RayScene& scene = Scene();
  const RandomRays rays(static_cast<size_t>(state.range(0)));
  RayHits hits;
  for (auto _ : state) {
    scene.CastRays(rays.origins, rays.directions, &hits);
    benchmark::DoNotOptimize(hits.t.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_CastRays)->Arg(1 << 16)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_CastRaysReference(benchmark::State& state) {
  const RayScene& scene = Scene();
  const RandomRays rays(static_cast<size_t>(state.range(0)));
  RayHits hits;
  for (auto _ : state) {
    reference::CastRaysReference(scene, rays.origins, rays.directions, &hits);
    benchmark::DoNotOptimize(hits.t.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_CastRaysReference)->Arg(1 << 16)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Occluded(benchmark::State& state) {
  const RayScene& scene = Scene();
  const RandomRays rays(static_cast<size_t>(state.range(0)));
  std::vector<uint8_t> occ;
  for (auto _ : state) {
    scene.Occluded(rays.origins, rays.directions, &occ);
    benchmark::DoNotOptimize(occ.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Occluded)->Arg(1 << 16)->UseRealTime()->Unit(benchmark::kMillisecond);

// Query points within ±10 cm of the unit sphere (the typical use: distances
// of samples near the surface). Far points on a smooth convex surface visit
// many leaves, since every leaf box near the tangent plane is a candidate.
void BM_ClosestPoints(benchmark::State& state) {
  const RayScene& scene = Scene();
  Rng rng(2);
  std::vector<Vec3f> points;
  for (int64_t i = 0; i < state.range(0); ++i) {
    const Vec3f dir = Vec3f(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
    points.push_back(dir * static_cast<float>(rng.Uniform(0.9, 1.1)));
  }
  ClosestPoints cp;
  for (auto _ : state) {
    scene.ComputeClosestPoints(points, &cp);
    benchmark::DoNotOptimize(cp.distance.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ClosestPoints)->Arg(1 << 14)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_BuildScene(benchmark::State& state) {
  auto mesh = Scene().instances()[0].shape->mesh_ptr();
  for (auto _ : state) {
    auto shape = MeshShape::Create(mesh);
    benchmark::DoNotOptimize(shape.ok());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(mesh->num_faces()));
}
BENCHMARK(BM_BuildScene)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ngf::geometry
