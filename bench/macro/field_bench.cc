// `ngf bench field`: forward + backward throughput of the Neural Graspness Field on the GraspNet
// default shapes (3 × 2.38 M plane floats), per plane set with its head: geometry + TSDF,
// appearance + colour, graspness + linear. One batch is one mapping iteration: 1000 rays × 40
// samples = 40,000 samples, laid out as the renderer does (per ray 32 stratified samples on
// [0, 1.2·D] plus 8 on D ± 1.5τ, sorted) for rays from a camera 0.5 m above the table to random
// points of a bumpy surface inside the box; the samples nearest the camera lie outside the box
// and read clamped border features. Each timed call is BackwardBatch (tiles of 128 over TBB:
// forward, backward, per-slot gradient accumulation, reduction). The reference is the scalar
// double-precision ReferenceField on one thread.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/field/field.h"
#include "ngf/field/reference_field.h"
#include "ngf/field/sparse_adam.h"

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

  // The scalar reference (geometry head), on a ray-major subset, single thread.
  const field::ReferenceField ref(field);
  const size_t m = options.quick ? 800 : 4000;
  field::ReferenceField::Gradients ref_grads(ref);
  Timer tr;
  for (size_t i = 0; i < m; ++i) {
    field::ReferenceField::OutputGrad g;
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
    const field::ReferenceField::Output o = ref.Forward(pts[i].cast<double>(), field::kAllHeads);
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
               {"adam_step_ms", Fixed(adam_ms, 2)},
               {"threads", std::to_string(threads)}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
