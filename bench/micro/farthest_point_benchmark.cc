// Micro-benchmarks of farthest-point sampling (grasp seeds, paper Eq. 7): the fast path at the
// detector's size (1024 seeds from 20k–200k surface points) and beside the O(N·k²) reference at a
// size the reference can do.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <vector>

#include "ngf/geometry/farthest_point.h"
#include "ngf/reference/farthest_point.h"

namespace ngf::geometry {
namespace {

std::vector<Vec3f> Cloud(size_t n) { return reference::RandomTabletopCloud(n, n); }

void BM_FpsFast(benchmark::State& state) {
  const std::vector<Vec3f> p = Cloud(static_cast<size_t>(state.range(0)));
  const int k = static_cast<int>(state.range(1));
  for (auto _ : state) {
    auto s = FarthestPointSample(p, k);
    if (!s.ok()) std::abort();
    benchmark::DoNotOptimize(s->data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(1));
}
BENCHMARK(BM_FpsFast)
    ->Args({5000, 128})
    ->Args({20000, 1024})
    ->Args({50000, 1024})
    ->Args({200000, 1024})
    ->Unit(benchmark::kMillisecond);

void BM_FpsReference(benchmark::State& state) {
  const std::vector<Vec3f> p = Cloud(static_cast<size_t>(state.range(0)));
  const int k = static_cast<int>(state.range(1));
  for (auto _ : state) {
    auto s = reference::FarthestPointSampleReference(p, k);
    benchmark::DoNotOptimize(s.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * state.range(1));
}
BENCHMARK(BM_FpsReference)->Args({5000, 128})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ngf::geometry
