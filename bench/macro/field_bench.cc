// `ngf bench field`: forward + backward throughput of the Neural Graspness Field on the GraspNet
// default shapes (3 × 2.38 M plane floats), per plane set with its head: geometry + TSDF,
// appearance + colour, graspness + linear. One batch is one mapping iteration: 1000 rays × 40
// samples = 40,000 samples, laid out as the renderer does (per ray 32 stratified samples on
// [0, 1.2·D] plus 8 on D ± 1.5τ, sorted) for rays from a camera 0.5 m above the table to random
// points of a bumpy surface inside the box; the samples nearest the camera lie outside the box
// and read clamped border features. Each timed call is BackwardBatch (tiles of 128 over TBB:
// forward, backward, per-slot gradient accumulation, reduction). The reference is the scalar
// double-precision ReferenceField on one thread.
//
// The "mapper layout" rows reproduce one mapping iteration of mapping::Mapper::RunPhase: 1000
// random pixels drawn evenly from 12 perception-space views (so rays cross the box from many
// directions and consecutive rays are far apart), 32 samples evenly on [box entry, 1.2·D] plus 8
// within D ± 1.5τ, merged and perturbed, with D the z-depth of a bumpy tabletop; tiles of 3 rays
// (120 samples), static slot partition, then the ordered Reduce and the sparse Adam step.
// Phase A: geometry + colour heads, both back-propagated; phase B: geometry forward, graspness
// forward + backward, only the graspness groups updated. A fresh batch every iteration; every
// other iteration runs SparseAdam::StepAndClear instead of Reduce + Step and is reported as the
// "fused" time. `--mapper_only` runs just these two rows.
//
// `--isa all` instead runs the headline kernels (the three sets, the folded geometry, a fold,
// an Adam step and the two mapper-layout iterations) on every kernel ISA the CPU has, in rounds
// that visit the ISAs in turns, and prints each ISA's figures and their ratios to the best.
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/cpu.h"
#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/field/field.h"
#include "ngf/field/folded_branch.h"
#include "ngf/field/sparse_adam.h"
#include "ngf/reference/reference_field.h"
#include "ngf/render/rays.h"
#include "ngf/render/samplers.h"
#include "ngf/sim/perception_space.h"

namespace ngf::bench {
namespace {

using field::BatchContext;
using field::FieldGradients;
using field::NeuralGraspnessField;

constexpr int kRays = 1000;
constexpr int kSamplesPerRay = 40;
constexpr double kTruncation = 0.04;

double SurfaceHeight(double x, double y) {
  return 0.05 + 0.04 * std::sin(9 * x) * std::cos(7 * y) + 0.02 * std::sin(23 * x + 1);
}

// Ray samples towards a bumpy surface, ray-major (the renderer's order).
std::vector<Vec3f> RaySamples(Rng& rng) {
  std::vector<Vec3f> pts;
  pts.reserve(kRays * kSamplesPerRay);
  const Vec3d o(0.05, -0.35, 0.5);
  std::vector<double> t(kSamplesPerRay);
  for (int r = 0; r < kRays; ++r) {
    const double x = rng.Uniform(-0.35, 0.35), y = rng.Uniform(-0.35, 0.35);
    const Vec3d s(x, y, SurfaceHeight(x, y));
    const double depth = (s - o).norm();
    const Vec3d d = (s - o) / depth;
    for (int i = 0; i < 32; ++i) t[i] = (i + rng.Uniform()) / 32 * 1.2 * depth;
    for (int i = 0; i < 8; ++i) {
      t[32 + i] = depth + (-1.5 + 3.0 * (i + rng.Uniform()) / 8) * kTruncation;
    }
    std::sort(t.begin(), t.end());
    for (double ti : t) pts.push_back((o + ti * d).cast<float>());
  }
  return pts;
}

// One mapper iteration's samples: ray-major, kSamplesPerRay per ray.
struct MapperBatch {
  std::vector<Vec3f> pts;
  std::vector<float> g_sdf, g_rgb, g_grasp;  // stand-ins for dL/d(outputs)
};

// z-depth of the first hit of the pixel ray o + t·d (unit camera-z d) with the bumpy tabletop,
// or 0 if it misses inside [t0, t1]: 2 mm march, then bisection.
float SurfaceDepth(const Vec3f& o, const Vec3f& d, float t0, float t1) {
  auto above = [&](float t) {
    const Vec3f p = o + t * d;
    return p.z() > SurfaceHeight(p.x(), p.y());
  };
  const float step = 0.002f / d.norm();
  for (float t = t0; t < t1; t += step) {
    if (above(t)) continue;
    float lo = std::max(t0, t - step), hi = t;
    for (int i = 0; i < 20; ++i) {
      const float mid = 0.5f * (lo + hi);
      (above(mid) ? lo : hi) = mid;
    }
    return hi;
  }
  return 0.0f;
}

std::vector<MapperBatch> MapperBatches(const Bounds3f& box, int count, Rng& rng) {
  constexpr int kViews = 12, kStratified = 32, kSurface = 8;
  const absl::StatusOr<sim::PerceptionSpace> space = sim::PerceptionSpace::Create();
  const CameraIntrinsics K = CameraIntrinsics::RealSenseD435();
  std::vector<MapperBatch> batches(count);
  for (MapperBatch& b : batches) {
    b.pts.reserve(kRays * kSamplesPerRay);
    for (int k = 0; k < kViews; ++k) {
      const SE3& T_W_C = space->pose(k * space->size() / kViews);
      std::vector<std::pair<int, int>> pixels(kRays / kViews);
      for (auto& [v, u] : pixels) {
        u = static_cast<int>(rng.UniformInt(K.width));
        v = static_cast<int>(rng.UniformInt(K.height));
      }
      for (const auto& [v, u] : pixels) {
        const render::Ray ray =
            render::PixelRay(K, T_W_C, static_cast<float>(u), static_cast<float>(v));
        float t0, t1;
        if (!render::IntersectBox(ray.origin, ray.direction, box, &t0, &t1)) continue;
        const float D = SurfaceDepth(ray.origin, ray.direction, t0, t1);
        if (D <= 0) continue;  // the mapper drops rays whose depth lies beyond the box
        float strat[kStratified], near[kSurface], t[kSamplesPerRay];
        render::EvenSamples(t0, std::max(t0 + 1e-4f, std::min(1.2f * D, t1)),
                            absl::MakeSpan(strat));
        render::NearSurfaceSamples(D, static_cast<float>(kTruncation), absl::MakeSpan(near));
        render::MergeSorted(strat, near, absl::MakeSpan(t));
        render::PerturbSamples(absl::MakeSpan(t), &rng);
        for (float ti : t) b.pts.push_back(ray.origin + ti * ray.direction);
      }
    }
    const size_t n = b.pts.size();
    b.g_sdf.resize(n);
    b.g_rgb.resize(3 * n);
    b.g_grasp.resize(n);
    for (float& g : b.g_sdf) g = static_cast<float>(rng.Uniform(-1e-3, 1e-3));
    for (float& g : b.g_rgb) g = static_cast<float>(rng.Uniform(-1e-3, 1e-3));
    for (float& g : b.g_grasp) g = static_cast<float>(rng.Uniform(-1e-3, 1e-3));
  }
  return batches;
}

struct MapperTiming {
  double samples = 0;    // per iteration
  double kernel_ms = 0;  // forward + backward over the slots (median)
  double reduce_ms = 0;  // total.Clear + Reduce (median)
  double adam_ms = 0;    // SparseAdam::Step (median)
  double iter_ms = 0;    // the three (median of the sums)
  size_t touched = 0;    // texels touched per plane set and iteration (first set trained)
  double fused_ms = 0;   // SparseAdam::StepAndClear instead of Reduce + Step (median)
};

// Mapper::RunPhase's field work on `batches` (cycled), `iterations` iterations after one
// warm-up round over every batch; odd iterations replace Reduce + Step by the fused
// StepAndClear (timed separately, back to back with the even ones).
MapperTiming RunMapperLayout(NeuralGraspnessField& field, const std::vector<MapperBatch>& batches,
                             bool grasp_phase, int slots, int iterations) {
  constexpr int kRaysPerTile = field::kMaxTile / kSamplesPerRay;
  const field::HeadMask heads =
      grasp_phase ? (field::kGeometry | field::kGraspness) : (field::kGeometry | field::kColor);
  absl::StatusOr<field::SparseAdam> adam = field::SparseAdam::Create(field);
  if (grasp_phase) {
    for (int g :
         {field::kGeometryPlanesGroup, field::kAppearancePlanesGroup, field::kDecodersGroup}) {
      (void)adam->set_lr(g, 0.0f);
    }
  }
  std::vector<field::FieldWorkspace> ws(slots);
  std::vector<std::unique_ptr<FieldGradients>> grads;
  for (int s = 0; s < slots; ++s) grads.push_back(std::make_unique<FieldGradients>(field));
  FieldGradients total(field);
  std::vector<double> kernel, reduce, step, iter, fused;
  size_t touched = 0;
  const int warmup = static_cast<int>(batches.size());
  for (int it = 0; it < warmup + iterations; ++it) {
    const MapperBatch& b = batches[it % batches.size()];
    const int num_rays = static_cast<int>(b.pts.size()) / kSamplesPerRay;
    const int num_tiles = (num_rays + kRaysPerTile - 1) / kRaysPerTile;
    Timer t;
    tbb::parallel_for(
        tbb::blocked_range<int>(0, slots, 1),
        [&](const tbb::blocked_range<int>& sr) {
          for (int s = sr.begin(); s != sr.end(); ++s) {
            const int lo = static_cast<int>(static_cast<int64_t>(num_tiles) * s / slots);
            const int hi = static_cast<int>(static_cast<int64_t>(num_tiles) * (s + 1) / slots);
            float sdf[field::kMaxTile], rgb[3 * field::kMaxTile], grasp[field::kMaxTile];
            for (int tile = lo; tile < hi; ++tile) {
              const size_t begin = static_cast<size_t>(tile) * kRaysPerTile * kSamplesPerRay;
              const size_t m =
                  std::min<size_t>(kRaysPerTile * kSamplesPerRay, b.pts.size() - begin);
              field::FieldOutputs out;
              out.sdf = absl::MakeSpan(sdf, m);
              if (grasp_phase) {
                out.grasp = absl::MakeSpan(grasp, m);
              } else {
                out.rgb = absl::MakeSpan(rgb, 3 * m);
              }
              field.Forward(absl::MakeConstSpan(b.pts).subspan(begin, m), heads, ws[s], out);
              field::FieldOutputGrads g;
              if (grasp_phase) {
                g.grasp = absl::MakeConstSpan(b.g_grasp).subspan(begin, m);
              } else {
                g.sdf = absl::MakeConstSpan(b.g_sdf).subspan(begin, m);
                g.rgb = absl::MakeConstSpan(b.g_rgb).subspan(3 * begin, 3 * m);
              }
              field.Backward(ws[s], g, grads[s].get());
            }
          }
        },
        tbb::simple_partitioner());
    const double k_ms = t.ElapsedMs();
    t.Reset();
    std::vector<FieldGradients*> parts;
    for (auto& g : grads) parts.push_back(g.get());
    if (it % 2 == 1) {
      // Every other iteration: the fused alternative, SparseAdam::StepAndClear.
      adam->StepAndClear(absl::MakeSpan(parts), &field);
      if (it >= warmup) fused.push_back(t.ElapsedMs());
      continue;
    }
    total.Clear();
    field::Reduce(absl::MakeSpan(parts), &total);
    const double r_ms = t.ElapsedMs();
    t.Reset();
    adam->Step(total, &field);
    const double a_ms = t.ElapsedMs();
    touched =
        total.touched_texels(grasp_phase ? field::kGraspnessBranch : field::kGeometryBranch).size();
    if (it >= warmup) {
      kernel.push_back(k_ms);
      reduce.push_back(r_ms);
      step.push_back(a_ms);
      iter.push_back(k_ms + r_ms + a_ms);
    }
  }
  double samples = 0;
  for (const MapperBatch& b : batches) samples += b.pts.size();
  return {samples / batches.size(),
          Median(kernel),
          Median(reduce),
          Median(step),
          Median(iter),
          touched,
          Median(fused)};
}

// Prints the two mapper-layout rows (phase A, phase B) and returns their rates and iteration
// times.
void MapperRows(const BenchOptions& options, int threads, NeuralGraspnessField& field,
                std::ostream& out, double msps[2], double iter_ms[2]) {
  Rng rng(77);
  const std::vector<MapperBatch> batches = MapperBatches(field.bounds_W(), 6, rng);
  const int iterations = options.quick ? 16 : 60;
  for (int phase = 0; phase < 2; ++phase) {
    const MapperTiming m = RunMapperLayout(field, batches, phase == 1, threads, iterations);
    msps[phase] = m.samples / m.kernel_ms * 1e-3;
    iter_ms[phase] = m.iter_ms;
    out << "field: mapper layout phase " << (phase == 0 ? "A (geometry+colour)" : "B (graspness)")
        << ": " << Fixed(m.samples, 0) << " samples, forward+backward " << Fixed(m.kernel_ms, 2)
        << " ms  " << Fixed(msps[phase], 2) << " Msamples/s, reduce " << Fixed(m.reduce_ms, 2)
        << " ms, Adam " << Fixed(m.adam_ms, 2) << " ms (fused StepAndClear " << Fixed(m.fused_ms, 2)
        << " ms), iteration " << Fixed(m.iter_ms, 2) << " ms (" << m.touched << " texels touched)"
        << std::endl;
  }
}

struct Timing {
  double wall_s;  // median wall-clock seconds per call
  double cpu_s;   // mean process CPU seconds per call
};

template <typename F>
Timing Time(int reps, F&& f) {
  std::vector<double> s;
  const double cpu0 = ProcessCpuSeconds();
  for (int i = 0; i < reps; ++i) {
    Timer t;
    f();
    s.push_back(t.ElapsedSeconds());
  }
  return {Median(s), (ProcessCpuSeconds() - cpu0) / reps};
}

// Per-ISA figures of CompareIsas: medians over the rounds.
struct IsaFigures {
  std::vector<double> set_ms[field::kNumBranches];  // BackwardBatch of one set + clear
  std::vector<double> folded_ms, fold_ms, adam_ms, mapper_ms[2];
};

// `ngf bench field --isa all`: the headline kernels on every runnable ISA, in rounds that visit
// the ISAs in turns (rotating which goes first), so the machine's drift hits all alike; one
// RESULT line per ISA and one with the ratios to the best ISA.
absl::Status CompareIsas(const BenchOptions& options, const std::vector<Isa>& isas, int threads,
                         NeuralGraspnessField& field, std::ostream& out) {
  Rng rng(2024);
  const std::vector<Vec3f> pts = RaySamples(rng);
  const size_t n = pts.size();
  std::vector<float> gsdf(n), grgb(3 * n), ggrasp(n), sdf(n);
  for (float& g : gsdf) g = static_cast<float>(rng.Uniform(-1, 1));
  for (float& g : grgb) g = static_cast<float>(rng.Uniform(-1, 1));
  for (float& g : ggrasp) g = static_cast<float>(rng.Uniform(-1, 1));
  const field::FieldOutputGrads grads = {gsdf, grgb, ggrasp};
  const std::vector<MapperBatch> batches = MapperBatches(field.bounds_W(), 4, rng);
  BatchContext ctx(field, threads);
  FieldGradients acc(field);
  NGF_ASSIGN_OR_RETURN(field::SparseAdam adam, field::SparseAdam::Create(field));
  field::FoldedBranch folded = field::FoldedBranch::Fold(field, field::kGeometryBranch);
  std::vector<IsaFigures> fig(isas.size());
  const int rounds = options.quick ? 3 : 9;
  out << "field: comparing " << isas.size() << " kernel ISAs in " << rounds << " rounds"
      << std::endl;
  for (int round = -1; round < rounds; ++round) {  // round −1 warms every ISA up
    for (size_t k = 0; k < isas.size(); ++k) {
      const size_t i = (k + static_cast<size_t>(round + 1)) % isas.size();
      const ScopedIsa scoped(isas[i]);
      NGF_RETURN_IF_ERROR(scoped.status());
      IsaFigures& f = fig[i];
      for (int b = 0; b < field::kNumBranches; ++b) {
        Timer t;
        NGF_RETURN_IF_ERROR(field::BackwardBatch(field, pts, 1u << b, grads, &ctx, &acc));
        acc.Clear();
        if (round >= 0) f.set_ms[b].push_back(t.ElapsedMs());
      }
      Timer t;
      tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4 * field::kMaxTile), [&](const auto& r) {
        folded.Evaluate(absl::MakeConstSpan(pts).subspan(r.begin(), r.size()),
                        absl::MakeSpan(sdf).subspan(r.begin(), r.size()));
      });
      const double folded_ms = t.ElapsedMs();
      t.Reset();
      folded.Update(field, field::kGeometryBranch);
      const double fold_ms = t.ElapsedMs();
      NGF_RETURN_IF_ERROR(field::BackwardBatch(field, pts, field::kAllHeads, grads, &ctx, &acc));
      t.Reset();
      adam.Step(acc, &field);
      const double adam_ms = t.ElapsedMs();
      acc.Clear();
      double mapper_ms[2];
      for (int phase = 0; phase < 2; ++phase) {
        mapper_ms[phase] =
            RunMapperLayout(field, batches, phase == 1, threads, options.quick ? 4 : 8).iter_ms;
      }
      if (round < 0) continue;
      f.folded_ms.push_back(folded_ms);
      f.fold_ms.push_back(fold_ms);
      f.adam_ms.push_back(adam_ms);
      for (int phase = 0; phase < 2; ++phase) f.mapper_ms[phase].push_back(mapper_ms[phase]);
    }
  }
  const char* set_keys[field::kNumBranches] = {"geometry_msamples_per_s", "color_msamples_per_s",
                                               "grasp_msamples_per_s"};
  std::vector<std::pair<std::string, std::string>> ratios;
  auto rate = [&](const std::vector<double>& ms) { return n / Median(ms) * 1e-3; };
  for (size_t i = 0; i < isas.size(); ++i) {
    const IsaFigures& f = fig[i];
    std::vector<std::pair<std::string, std::string>> kv = {{"isa", IsaName(isas[i])}};
    for (int b = 0; b < field::kNumBranches; ++b) {
      kv.push_back({set_keys[b], Fixed(rate(f.set_ms[b]), 2)});
    }
    kv.push_back({"geometry_folded_msamples_per_s", Fixed(rate(f.folded_ms), 2)});
    kv.push_back({"fold_ms", Fixed(Median(f.fold_ms), 2)});
    kv.push_back({"adam_step_ms", Fixed(Median(f.adam_ms), 2)});
    kv.push_back({"mapper_a_iteration_ms", Fixed(Median(f.mapper_ms[0]), 2)});
    kv.push_back({"mapper_b_iteration_ms", Fixed(Median(f.mapper_ms[1]), 2)});
    kv.push_back({"threads", std::to_string(threads)});
    PrintResult(out, "field", kv);
    if (i == 0) continue;
    // Throughput ratios (this ISA / the best), so < 1 means slower.
    const IsaFigures& best = fig[0];
    const std::string p = std::string(IsaName(isas[i])) + "_vs_" + IsaName(isas[0]) + "_";
    for (int b = 0; b < field::kNumBranches; ++b) {
      ratios.push_back(
          {p + field::BranchName(b), Fixed(Median(best.set_ms[b]) / Median(f.set_ms[b]), 3)});
    }
    ratios.push_back({p + "folded", Fixed(Median(best.folded_ms) / Median(f.folded_ms), 3)});
    ratios.push_back({p + "adam", Fixed(Median(best.adam_ms) / Median(f.adam_ms), 3)});
    ratios.push_back(
        {p + "mapper_a", Fixed(Median(best.mapper_ms[0]) / Median(f.mapper_ms[0]), 3)});
    ratios.push_back(
        {p + "mapper_b", Fixed(Median(best.mapper_ms[1]) / Median(f.mapper_ms[1]), 3)});
  }
  ratios.push_back({"rounds", std::to_string(rounds)});
  ratios.push_back({"isa", "all"});
  PrintResult(out, "field_isa_ratios", ratios);
  return absl::OkStatus();
}

}  // namespace

absl::Status RunFieldBench(const BenchOptions& options, std::ostream& out) {
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<size_t>(threads));
  out << "field: threads=" << threads << (options.quick ? " (quick)" : "") << std::endl;

  Timer t_create;
  NGF_ASSIGN_OR_RETURN(NeuralGraspnessField field,
                       NeuralGraspnessField::Create(field::FieldConfig()));
  out << "field: GraspNet shapes, " << field.num_params() << " parameters ("
      << Fixed(t_create.ElapsedSeconds(), 2) << " s to create)" << std::endl;

  if (const std::vector<Isa> isas = IsasToCompare(options); !isas.empty()) {
    return CompareIsas(options, isas, threads, field, out);
  }
  if (options.extra.count("mapper_only")) {  // --mapper_only: just the mapper-layout rows
    double msps[2], iter_ms[2];
    MapperRows(options, threads, field, out, msps, iter_ms);
    PrintResult(out, "field",
                {{"mapper_a_msamples_per_s", Fixed(msps[0], 2)},
                 {"mapper_b_msamples_per_s", Fixed(msps[1], 2)},
                 {"mapper_a_iteration_ms", Fixed(iter_ms[0], 2)},
                 {"mapper_b_iteration_ms", Fixed(iter_ms[1], 2)},
                 {"threads", std::to_string(threads)}});
    return absl::OkStatus();
  }

  Rng rng(2024);
  const std::vector<Vec3f> pts = RaySamples(rng);
  const size_t n = pts.size();
  size_t outside = 0;
  for (const Vec3f& p : pts) outside += !field.bounds_W().Contains(p);
  out << "field: " << kRays << " rays x " << kSamplesPerRay << " samples = " << n
      << " samples towards a bumpy surface; " << Fixed(100.0 * outside / n, 1)
      << "% outside the box (border-clamped)" << std::endl;

  std::vector<float> gsdf(n), grgb(3 * n), ggrasp(n);
  for (float& g : gsdf) g = static_cast<float>(rng.Uniform(-1, 1));
  for (float& g : grgb) g = static_cast<float>(rng.Uniform(-1, 1));
  for (float& g : ggrasp) g = static_cast<float>(rng.Uniform(-1, 1));
  const field::FieldOutputGrads grads = {gsdf, grgb, ggrasp};

  BatchContext ctx(field, threads);
  FieldGradients acc(field);
  const int reps = options.quick ? 5 : 20;
  const char* names[field::kNumBranches] = {"geometry+tsdf", "appearance+colour",
                                            "graspness+linear"};
  double msps[field::kNumBranches], cpu_msps[field::kNumBranches];
  double clear_ms = 0;
  for (int b = 0; b < field::kNumBranches; ++b) {
    const field::HeadMask head = 1u << b;
    // Warm-up: allocates the slot gradients, faults the pages in.
    NGF_RETURN_IF_ERROR(field::BackwardBatch(field, pts, head, grads, &ctx, &acc));
    acc.Clear();
    const Timing t = Time(reps, [&] {
      (void)field::BackwardBatch(field, pts, head, grads, &ctx, &acc);
      acc.Clear();
    });
    const double s = t.wall_s;
    Timer tc;
    (void)field::BackwardBatch(field, pts, head, grads, &ctx, &acc);
    const size_t touched = acc.touched_texels(b).size();
    tc.Reset();
    acc.Clear();
    clear_ms += tc.ElapsedMs();
    msps[b] = n / s * 1e-6;
    cpu_msps[b] = n / t.cpu_s * 1e-6;
    out << "field: " << names[b] << " forward+backward+clear " << Fixed(s * 1e3, 2) << " ms/batch  "
        << Fixed(msps[b], 2) << " Msamples/s  " << Fixed(cpu_msps[b], 2) << " Msamples/cpu-s  ("
        << touched << " texels touched)" << std::endl;
  }

  // All three heads at once, forward only (what planning and meshing run).
  std::vector<float> sdf(n), rgb(3 * n), grasp(n);
  const field::FieldOutputs outs = {absl::MakeSpan(sdf), absl::MakeSpan(rgb),
                                    absl::MakeSpan(grasp)};
  NGF_RETURN_IF_ERROR(field::ForwardBatch(field, pts, field::kAllHeads, outs, &ctx));
  const double fwd_s = Time(reps, [&] {
                         (void)field::ForwardBatch(field, pts, field::kAllHeads, outs, &ctx);
                       }).wall_s;
  const double fwd_msps = n / fwd_s * 1e-6;
  out << "field: all heads forward only " << Fixed(fwd_s * 1e3, 2) << " ms/batch  "
      << Fixed(fwd_msps, 2) << " Msamples/s" << std::endl;

  // Geometry inference: Forward vs the folded branch (what phase B, the mesh refresh and Render
  // run), alternating so that both see the same machine state.
  Timer tf;
  const field::FoldedBranch folded = field::FoldedBranch::Fold(field, field::kGeometryBranch);
  const double fold_ms = tf.ElapsedMs();
  std::vector<double> geo_fwd, geo_folded;
  for (int r = 0; r < reps; ++r) {
    geo_fwd.push_back(Time(1, [&] {
                        (void)field::ForwardBatch(field, pts, field::kGeometry,
                                                  {absl::MakeSpan(sdf), {}, {}}, &ctx);
                      }).wall_s);
    geo_folded.push_back(
        Time(1, [&] {
          tbb::parallel_for(
              tbb::blocked_range<size_t>(0, n, 4 * field::kMaxTile), [&](const auto& rr) {
                folded.Evaluate(absl::MakeConstSpan(pts).subspan(rr.begin(), rr.size()),
                                absl::MakeSpan(grasp).subspan(rr.begin(), rr.size()));
              });
        }).wall_s);
  }
  const double geo_fwd_msps = n / Median(geo_fwd) * 1e-6;
  const double geo_folded_msps = n / Median(geo_folded) * 1e-6;
  double fold_err = 0;
  for (size_t i = 0; i < n; ++i) fold_err = std::max(fold_err, double(std::abs(sdf[i] - grasp[i])));
  out << "field: geometry forward only " << Fixed(geo_fwd_msps, 2) << " Msamples/s, folded "
      << Fixed(geo_folded_msps, 2) << " Msamples/s (" << Fixed(geo_folded_msps / geo_fwd_msps, 2)
      << "x; fold " << Fixed(fold_ms, 2) << " ms, max |diff| " << fold_err << ")" << std::endl;

  // Sparse Adam steps after full (all heads) iterations; the first step also faults the moment
  // pages in, so the median of the following ones is reported.
  NGF_ASSIGN_OR_RETURN(field::SparseAdam adam, field::SparseAdam::Create(field));
  NGF_RETURN_IF_ERROR(field::BackwardBatch(field, pts, field::kAllHeads, grads, &ctx, &acc));
  Timer ta;
  adam.Step(acc, &field);
  const double first_adam_ms = ta.ElapsedMs();
  std::vector<double> adam_times;
  for (int i = 0; i < (options.quick ? 3 : 7); ++i) {
    ta.Reset();
    adam.Step(acc, &field);
    adam_times.push_back(ta.ElapsedMs());
  }
  const double adam_ms = Median(adam_times);
  acc.Clear();
  out << "field: sparse Adam step (all groups) " << Fixed(adam_ms, 2) << " ms (first step "
      << Fixed(first_adam_ms, 2) << " ms), gradient clear "
      << Fixed(clear_ms / field::kNumBranches, 2) << " ms" << std::endl;

  // The mapper's layout: whole iterations (phase A, then phase B) on fresh scattered rays.
  double mapper_msps[2], mapper_iter_ms[2];
  MapperRows(options, threads, field, out, mapper_msps, mapper_iter_ms);

  // The scalar reference (geometry head), on a ray-major subset, single thread.
  const reference::ReferenceField ref(field);
  const size_t m = options.quick ? 800 : 4000;
  reference::ReferenceField::Gradients ref_grads(ref);
  Timer tr;
  for (size_t i = 0; i < m; ++i) {
    reference::ReferenceField::OutputGrad g;
    g.sdf = gsdf[i];
    ref.Backward(pts[i].cast<double>(), field::kGeometry, g, &ref_grads);
  }
  const double ref_msps = m / tr.ElapsedSeconds() * 1e-6;
  out << "field: reference (scalar, double, 1 thread) geometry forward+backward "
      << Fixed(ref_msps, 3) << " Msamples/s" << std::endl;

  // The fast path must reproduce the reference on that subset.
  NGF_RETURN_IF_ERROR(field::ForwardBatch(field, pts, field::kAllHeads, outs, &ctx));
  size_t mismatches = 0;
  for (size_t i = 0; i < m; ++i) {
    const reference::ReferenceField::Output o =
        ref.Forward(pts[i].cast<double>(), field::kAllHeads);
    bool same = std::abs(o.sdf - sdf[i]) <= 1e-5 && std::abs(o.grasp - grasp[i]) <= 1e-5;
    for (int k = 0; k < 3; ++k) same &= std::abs(o.rgb[k] - rgb[3 * i + k]) <= 1e-5;
    mismatches += !same;
  }
  if (mismatches > 0) {
    return Internal("field: the fast forward disagrees with ReferenceField on ", mismatches, " of ",
                    m, " samples");
  }

  PrintResult(out, "field",
              {{"geometry_msamples_per_s", Fixed(msps[0], 2)},
               {"color_msamples_per_s", Fixed(msps[1], 2)},
               {"grasp_msamples_per_s", Fixed(msps[2], 2)},
               {"reference_msamples_per_s", Fixed(ref_msps, 3)},
               {"geometry_msamples_per_cpu_s", Fixed(cpu_msps[0], 2)},
               {"color_msamples_per_cpu_s", Fixed(cpu_msps[1], 2)},
               {"grasp_msamples_per_cpu_s", Fixed(cpu_msps[2], 2)},
               {"forward_all_heads_msamples_per_s", Fixed(fwd_msps, 2)},
               {"geometry_forward_msamples_per_s", Fixed(geo_fwd_msps, 2)},
               {"geometry_folded_msamples_per_s", Fixed(geo_folded_msps, 2)},
               {"fold_ms", Fixed(fold_ms, 2)},
               {"adam_step_ms", Fixed(adam_ms, 2)},
               {"mapper_a_msamples_per_s", Fixed(mapper_msps[0], 2)},
               {"mapper_b_msamples_per_s", Fixed(mapper_msps[1], 2)},
               {"mapper_a_iteration_ms", Fixed(mapper_iter_ms[0], 2)},
               {"mapper_b_iteration_ms", Fixed(mapper_iter_ms[1], 2)},
               {"threads", std::to_string(threads)}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
