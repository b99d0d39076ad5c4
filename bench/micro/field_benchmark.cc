// Micro-benchmarks of the field: one tile (kMaxTile samples) forward and forward+backward per
// head on the GraspNet default shapes, batches through TBB, and the scalar reference. Points
// are either random inside the box (incoherent: the pessimistic case for the plane gathers and
// scatters) or ray-ordered samples (40 per ray, 32 stratified to 1.2x the depth + 8 within
// ±6 cm of it, towards random points of a plane 5 cm above the table; the renderer's order).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/field/field.h"
#include "ngf/reference/reference_field.h"

namespace ngf::field {
namespace {

using reference::ReferenceField;

// With --benchmark_repetitions, also report the fastest repetition (robust on a shared host).
double Min(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

const NeuralGraspnessField& Field() {
  static const NeuralGraspnessField* field = [] {
    absl::StatusOr<NeuralGraspnessField> f = NeuralGraspnessField::Create(FieldConfig());
    if (!f.ok()) std::abort();
    return new NeuralGraspnessField(*std::move(f));
  }();
  return *field;
}

std::vector<Vec3f> Points(size_t n, bool rays = false) {
  Rng rng(5);
  const Bounds3f& b = Field().bounds_W();
  std::vector<Vec3f> p(n);
  if (!rays) {
    for (Vec3f& x : p) {
      for (int i = 0; i < 3; ++i) x[i] = static_cast<float>(rng.Uniform(b.min[i], b.max[i]));
    }
    return p;
  }
  const Vec3d o(0.05, -0.35, 0.5);
  std::vector<double> t(40);
  for (size_t i = 0; i < n; i += 40) {
    const Vec3d s(rng.Uniform(-0.35, 0.35), rng.Uniform(-0.35, 0.35), 0.05);
    const double depth = (s - o).norm();
    for (int k = 0; k < 32; ++k) t[k] = (k + rng.Uniform()) / 32 * 1.2 * depth;
    for (int k = 0; k < 8; ++k) t[32 + k] = depth + (-1.5 + 3.0 * (k + rng.Uniform()) / 8) * 0.04;
    std::sort(t.begin(), t.end());
    for (size_t k = 0; k < 40 && i + k < n; ++k) {
      p[i + k] = (o + t[k] * (s - o) / depth).cast<float>();
    }
  }
  return p;
}

// range(0): branch; range(1): 1 = ray-ordered points, 0 = random.
void BM_TileForward(benchmark::State& state) {
  const NeuralGraspnessField& field = Field();
  const HeadMask head = 1u << state.range(0);
  const std::vector<Vec3f> pts = Points(64 * kMaxTile, state.range(1) != 0);
  FieldWorkspace ws;
  size_t tile = 0;
  for (auto _ : state) {
    field.Forward(absl::MakeConstSpan(pts).subspan(tile * kMaxTile, kMaxTile), head, ws, {});
    tile = (tile + 1) % 64;
  }
  state.SetItemsProcessed(state.iterations() * kMaxTile);
}
BENCHMARK(BM_TileForward)->ArgsProduct({{0, 1, 2}, {0, 1}})->ComputeStatistics("min", Min);

void BM_TileForwardBackward(benchmark::State& state) {
  const NeuralGraspnessField& field = Field();
  const HeadMask head = 1u << state.range(0);
  const std::vector<Vec3f> pts = Points(64 * kMaxTile, state.range(1) != 0);
  const std::vector<float> g(3 * kMaxTile, 0.5f);
  FieldWorkspace ws;
  FieldGradients grads(field);
  size_t tile = 0;
  for (auto _ : state) {
    field.Forward(absl::MakeConstSpan(pts).subspan(tile * kMaxTile, kMaxTile), head, ws, {});
    field.Backward(ws, {g, g, g}, &grads);
    tile = (tile + 1) % 64;
    if (tile == 0) grads.Clear();
  }
  state.SetItemsProcessed(state.iterations() * kMaxTile);
}
BENCHMARK(BM_TileForwardBackward)->ArgsProduct({{0, 1, 2}, {0, 1}})->ComputeStatistics("min", Min);

// 40k samples, geometry head, through BackwardBatch (all threads); range(0) as range(1) above.
void BM_BackwardBatch(benchmark::State& state) {
  const NeuralGraspnessField& field = Field();
  const std::vector<Vec3f> pts = Points(40000, state.range(0) != 0);
  const std::vector<float> g(pts.size(), 0.5f);
  BatchContext ctx(field);
  FieldGradients grads(field);
  for (auto _ : state) {
    if (!BackwardBatch(field, pts, kGeometry, {g, {}, {}}, &ctx, &grads).ok()) std::abort();
    grads.Clear();
  }
  state.SetItemsProcessed(state.iterations() * pts.size());
}
BENCHMARK(BM_BackwardBatch)
    ->Arg(0)
    ->Arg(1)
    ->UseRealTime()
    ->ComputeStatistics("min", Min)
    ->Unit(benchmark::kMillisecond);

void BM_ReferenceForwardBackward(benchmark::State& state) {
  const NeuralGraspnessField& field = Field();
  static const ReferenceField* ref = new ReferenceField(field);
  const std::vector<Vec3f> pts = Points(1024);
  ReferenceField::Gradients grads(*ref);
  ReferenceField::OutputGrad g;
  g.sdf = 0.5;
  size_t i = 0;
  for (auto _ : state) {
    ref->Backward(pts[i].cast<double>(), kGeometry, g, &grads);
    i = (i + 1) % pts.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReferenceForwardBackward);

}  // namespace
}  // namespace ngf::field
