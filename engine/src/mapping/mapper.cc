#include "ngf/mapping/mapper.h"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "mapping/surface_crossing.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/mapping/train_batch.h"
#include "ngf/mapping/train_tile.h"
#include "ngf/render/rays.h"
#include "ngf/render/samplers.h"
#include "ngf/render/volume.h"

namespace ngf::mapping {
namespace {

using field::FieldGradients;
using field::FieldWorkspace;
using field::kMaxTile;

// Per task slot: the tile step's scratch and the slot's gradient accumulators.
struct Slot {
  TileSlot tile;
  std::unique_ptr<FieldGradients> grads;
};

// Iterations whose rays and samples are drawn together (in parallel).
constexpr int kDrawChunk = 10;

}  // namespace

struct Mapper::TrainBuffers {
  std::vector<Slot> slots;
};

Mapper::Mapper(const MapperConfig& config) : config_(config), rng_(config.seed) {}
Mapper::~Mapper() = default;

absl::Status MapperConfig::Validate() const {
  NGF_RETURN_IF_ERROR(field.Validate());
  if (!(truncation_m > 0))
    return InvalidArgument("mapper truncation_m must be > 0, got ", truncation_m);
  if (n_stratified < 2 || n_surface < 0 || n_stratified + n_surface > kMaxTile) {
    return InvalidArgument("mapper needs n_stratified >= 2, n_surface >= 0 and their sum <= ",
                           kMaxTile, "; got ", n_stratified, " and ", n_surface);
  }
  // Upper bounds: one setting must not ask for unbounded memory (a batch holds ≈ 2.4 KB per ray
  // over the iterations drawn together; a task slot ≈ 10 MB) or work.
  constexpr int kMaxRays = 100000, kMaxIterations = 1000000, kMaxSlots = 256;
  if (rays_per_iteration < 1 || rays_per_iteration > kMaxRays) {
    return InvalidArgument("mapper rays_per_iteration must be in [1, ", kMaxRays, "], got ",
                           rays_per_iteration);
  }
  if (first_view_iterations < 0 || iterations_per_phase < 0 ||
      first_view_iterations > kMaxIterations || iterations_per_phase > kMaxIterations) {
    return InvalidArgument("mapper iterations must be in [0, ", kMaxIterations,
                           "], got first_view_iterations=", first_view_iterations,
                           " iterations_per_phase=", iterations_per_phase);
  }
  if (num_slots < 0 || num_slots > kMaxSlots) {
    return InvalidArgument("mapper num_slots must be in [0, ", kMaxSlots,
                           "] (0: one per core), got ", num_slots);
  }
  if (!(first_view_lr_factor > 0) || !(plane_lr >= 0) || !(decoder_lr >= 0)) {
    return InvalidArgument(
        "mapper learning rates must be >= 0 (factor > 0), got plane_lr=", plane_lr,
        " decoder_lr=", decoder_lr, " first_view_lr_factor=", first_view_lr_factor);
  }
  if (!(head_weight_threshold >= 0) || !(head_weight_threshold < 1)) {
    return InvalidArgument("mapper head_weight_threshold must be in [0, 1), got ",
                           head_weight_threshold);
  }
  if (!(geometry_backward_skip >= 0) || !(geometry_backward_skip < 1)) {
    return InvalidArgument("mapper geometry_backward_skip must be in [0, 1), got ",
                           geometry_backward_skip);
  }
  const render::LossWeights& w = weights;
  for (const auto& [name, value] : {std::pair<const char*, float>{"free_space", w.free_space},
                                    {"sdf_center", w.sdf_center},
                                    {"sdf_tail", w.sdf_tail},
                                    {"depth", w.depth},
                                    {"color", w.color},
                                    {"graspness", w.graspness}}) {
    if (!(value >= 0) || !std::isfinite(value)) {
      return InvalidArgument("mapper loss weight weights.", name, " must be finite and >= 0, got ",
                             value);
    }
  }
  if (max_window_random < 0 || max_window_random > 10000) {
    return InvalidArgument("mapper max_window_random must be in [0, 10000], got ",
                           max_window_random);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Mapper>> Mapper::Create(const MapperConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  auto m = std::unique_ptr<Mapper>(new Mapper(config));
  NGF_ASSIGN_OR_RETURN(auto f, field::NeuralGraspnessField::Create(config.field));
  m->field_ = std::make_unique<field::NeuralGraspnessField>(std::move(f));
  NGF_ASSIGN_OR_RETURN(auto adam, field::SparseAdam::Create(*m->field_));
  m->adam_ = std::make_unique<field::SparseAdam>(std::move(adam));
  return m;
}

namespace {

// A view's graspness target: empty, or the frame's size with every value in [0, 1].
absl::Status CheckGraspnessTarget(const RgbdFrame& frame, const FloatImage& graspness) {
  if (!graspness.empty() &&
      (graspness.width() != frame.intrinsics.width ||
       graspness.height() != frame.intrinsics.height || graspness.channels() != 1)) {
    return InvalidArgument("graspness target is ", graspness.width(), "x", graspness.height(), "x",
                           graspness.channels(), ", frame is ", frame.intrinsics.width, "x",
                           frame.intrinsics.height, "x1");
  }
  for (int v = 0; v < graspness.height(); ++v) {
    for (int u = 0; u < graspness.width(); ++u) {
      const float g = graspness.at(u, v);
      if (!(g >= 0.0f && g <= 1.0f)) {
        return InvalidArgument("graspness target at pixel (", u, ", ", v, ") is ", g,
                               ": must be in [0, 1]");
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status Mapper::CheckFrame(const RgbdFrame& frame, const FloatImage& graspness) const {
  NGF_RETURN_IF_ERROR(frame.Validate());
  NGF_RETURN_IF_ERROR(CheckGraspnessTarget(frame, graspness));
  size_t valid = 0, inside = 0, bad = 0;
  const Bounds3f& box = field_->bounds_W();
  for (int v = 0; v < frame.depth_m.height(); ++v) {
    for (int u = 0; u < frame.depth_m.width(); ++u) {
      const float z = frame.depth_m.at(u, v);
      if (!std::isfinite(z) || z < 0) {
        ++bad;
        continue;
      }
      if (z == 0) continue;
      ++valid;
      if ((v % 4) == 0 && (u % 4) == 0) {
        const Vec3f p = (frame.T_W_C * frame.intrinsics.Backproject(u, v, z)).cast<float>();
        inside += box.Contains(p);
      }
    }
  }
  if (bad > 0) return InvalidArgument("frame depth has ", bad, " negative or non-finite pixels");
  if (valid == 0) return InvalidArgument("frame depth has no valid pixel (all zero)");
  if (inside == 0) {
    return InvalidArgument("no depth of the frame lies inside the field bounds x [", box.min.x(),
                           ", ", box.max.x(), "] y [", box.min.y(), ", ", box.max.y(), "] z [",
                           box.min.z(), ", ", box.max.z(), "]");
  }
  return absl::OkStatus();
}

absl::StatusOr<ObserveStats> Mapper::Observe(const RgbdFrame& frame, const FloatImage& graspness,
                                             const TargetAfterGeometry& after_geometry) {
  NGF_RETURN_IF_ERROR(CheckFrame(frame, graspness));
  Timer total;
  keyframes_.push_back(Keyframe::FromFrame(frame, graspness));
  ObserveStats stats;
  stats.keyframe = static_cast<int>(keyframes_.size()) - 1;
  const std::vector<int> window = SelectWindow(keyframes_, config_.max_window_random, &rng_);
  stats.window_size = static_cast<int>(window.size());
  const bool first = keyframes_.size() == 1;
  const float f = first ? config_.first_view_lr_factor : 1.0f;
  const int iters = first ? config_.first_view_iterations : config_.iterations_per_phase;
  using field::PlaneGroup;
  // Phase A: geometry and appearance.
  NGF_RETURN_IF_ERROR(adam_->set_lr(field::kGeometryPlanesGroup, config_.plane_lr * f));
  NGF_RETURN_IF_ERROR(adam_->set_lr(field::kAppearancePlanesGroup, config_.plane_lr * f));
  NGF_RETURN_IF_ERROR(adam_->set_lr(field::kDecodersGroup, config_.decoder_lr * f));
  NGF_RETURN_IF_ERROR(adam_->set_lr(field::kGraspnessPlanesGroup, 0.0f));
  NGF_RETURN_IF_ERROR(adam_->set_lr(field::kGraspDecoderGroup, 0.0f));
  folded_current_ = false;
  folded_graspness_current_ = false;
  stats.phase_a = RunPhase(window, iters, false);
  // The geometry is frozen from here to the next Observe.
  Timer fold;
  folded_geometry_.Update(*field_, field::kGeometryBranch);
  folded_current_ = true;
  stats.fold_s = fold.ElapsedSeconds();
  if (after_geometry) {
    Timer target_timer;
    absl::StatusOr<FloatImage> target = after_geometry(*this, frame);
    if (target.ok()) {
      if (absl::Status st = CheckGraspnessTarget(frame, *target); !st.ok()) target = st;
    }
    if (!target.ok()) stats.target_error = std::string(target.status().message());
    keyframes_.back() = Keyframe::FromFrame(frame, target.ok() ? *target : FloatImage());
    stats.target_s = target_timer.ElapsedSeconds();
  }
  // Phase B: graspness with geometry frozen.
  if (config_.train_graspness) {
    bool any_target = false;
    for (int k : window) any_target |= keyframes_[k].has_graspness();
    if (any_target) {
      NGF_RETURN_IF_ERROR(adam_->set_lr(field::kGeometryPlanesGroup, 0.0f));
      NGF_RETURN_IF_ERROR(adam_->set_lr(field::kAppearancePlanesGroup, 0.0f));
      NGF_RETURN_IF_ERROR(adam_->set_lr(field::kDecodersGroup, 0.0f));
      NGF_RETURN_IF_ERROR(adam_->set_lr(field::kGraspnessPlanesGroup, config_.plane_lr * f));
      NGF_RETURN_IF_ERROR(adam_->set_lr(field::kGraspDecoderGroup, config_.decoder_lr * f));
      stats.phase_b = RunPhase(window, iters, true);
    }
  }
  // The graspness is frozen from here to the next Observe too.
  Timer fold_graspness;
  folded_graspness_.Update(*field_, field::kGraspnessBranch);
  folded_graspness_current_ = true;
  stats.fold_s += fold_graspness.ElapsedSeconds();
  if (config_.release_scratch) train_.reset();  // MapperConfig::release_scratch
  stats.total_s = total.ElapsedSeconds();
  return stats;
}

PhaseStats Mapper::RunPhase(const std::vector<int>& window, int iterations, bool grasp_phase) {
  PhaseStats ps;
  Timer timer;
  const int spr = config_.n_stratified + config_.n_surface;
  const int rays_per_tile = std::max(1, kMaxTile / spr);
  const int num_slots =
      config_.num_slots > 0 ? config_.num_slots : tbb::info::default_concurrency();
  if (train_ == nullptr || static_cast<int>(train_->slots.size()) != num_slots) {
    train_ = std::make_unique<TrainBuffers>();
    train_->slots.resize(num_slots);
    for (Slot& s : train_->slots) {
      s.grads = std::make_unique<FieldGradients>(*field_);
      s.tile.grads = s.grads.get();
    }
  }
  std::vector<Slot>& slots = train_->slots;
  const TileOptions options = TileOptions::FromConfig(config_, grasp_phase);
  std::vector<TrainBatch> batches(kDrawChunk);

  for (int it = 0; it < iterations; ++it) {
    // 1. Rays and samples, drawn for kDrawChunk iterations at a time in
    // parallel (they do not depend on the field, and the surface guide is
    // fixed during a phase); iteration `it` uses its own stream, seeded from
    // one draw of the mapper's RNG, so the result does not depend on threads.
    Timer stage;
    if (it % kDrawChunk == 0) {
      const int m = std::min(kDrawChunk, iterations - it);
      std::vector<uint64_t> seeds(m);
      for (uint64_t& sd : seeds) sd = rng_.NextU64();
      tbb::parallel_for(0, m, [&](int j) {
        DrawTrainBatch(keyframes_, window, field_->bounds_W(), surface_guide_.get(), config_,
                       grasp_phase, seeds[j], &batches[j]);
      });
    }
    const TrainBatch& batch = batches[it % kDrawChunk];
    const int num_rays = static_cast<int>(batch.rays.size());
    ps.sampling_s += stage.ElapsedSeconds();
    if (num_rays == 0) continue;
    stage.Reset();

    // 2. The tile steps (forward → render → loss → backward), tiles round-robin
    // over the slots (rays are grouped by keyframe, so contiguous halves would
    // give the slots unequal work); a fixed assignment keeps the result
    // independent of scheduling.
    const int num_tiles = (num_rays + rays_per_tile - 1) / rays_per_tile;
    tbb::parallel_for(
        tbb::blocked_range<int>(0, num_slots, 1),
        [&](const tbb::blocked_range<int>& sr) {
          for (int s = sr.begin(); s != sr.end(); ++s) {
            TileSlot& slot = slots[s].tile;
            slot.terms = render::LossTerms();
            slot.samples = slot.head_samples = slot.backward_samples = 0;
            for (int tile = s; tile < num_tiles; tile += num_slots) {
              const int r_lo = tile * rays_per_tile;
              const int r_hi = std::min(num_rays, r_lo + rays_per_tile);
              if (grasp_phase) {
                TrainGraspnessTile(*field_, folded_geometry_, batch, r_lo, r_hi, options, &slot);
              } else {
                TrainGeometryTile(*field_, batch, r_lo, r_hi, options, &slot);
              }
            }
          }
        },
        tbb::simple_partitioner());
    ps.field_s += stage.ElapsedSeconds();
    stage.Reset();

    // 3. Ordered reduction of the slot gradients and the Adam step, in one pass.
    std::vector<FieldGradients*> parts;
    render::LossTerms terms;
    for (Slot& s : slots) {
      parts.push_back(s.grads.get());
      terms.Add(s.tile.terms);
      ps.samples += s.tile.samples;
      ps.head_samples += s.tile.head_samples;
      ps.backward_samples += s.tile.backward_samples;
    }
    adam_->StepAndClear(parts, field_.get());  // ordered reduction fused with the step
    ps.optimizer_s += stage.ElapsedSeconds();
    const double loss = terms.Total(config_.weights);
    if (ps.iterations == 0) ps.first_loss = loss;
    ps.last_loss = loss;
    ps.last_terms = terms;
    ++ps.iterations;
  }
  ps.seconds = timer.ElapsedSeconds();
  return ps;
}

absl::StatusOr<RenderedView> Mapper::Render(const CameraIntrinsics& K, const SE3& T_W_C,
                                            const DepthImage* guide, float head_threshold) const {
  NGF_RETURN_IF_ERROR(K.Validate());
  if (!(head_threshold < 1)) {
    return InvalidArgument("render head_threshold must be < 1, got ", head_threshold);
  }
  if (auto pose = SE3::FromMatrix(T_W_C.matrix()); !pose.ok()) {
    return Annotate(pose.status(), "render T_W_C");
  }
  if (guide != nullptr && (guide->width() != K.width || guide->height() != K.height)) {
    return InvalidArgument("guide depth is ", guide->width(), "x", guide->height(),
                           ", intrinsics are ", K.width, "x", K.height);
  }
  RenderedView out;
  out.depth_m = DepthImage(K.width, K.height, 1, 0.0f);
  out.rgb = FloatImage(K.width, K.height, 3, 0.0f);
  out.graspness = FloatImage(K.width, K.height, 1, 0.0f);
  out.weight_sum = FloatImage(K.width, K.height, 1, 0.0f);
  out.surface_depth_m = DepthImage(K.width, K.height, 1, 0.0f);
  const int ns = config_.n_stratified, nf = config_.n_surface, spr = ns + nf;
  const float tau = config_.truncation_m;
  const float spacing = config_.spacing_unit();
  const float thr = head_threshold < 0 ? config_.head_weight_threshold : head_threshold;
  const Bounds3f& box = field_->bounds_W();
  const int num_pixels = K.width * K.height;
  // The TSDF through the folded geometry (the mapper's, or one folded here).
  field::FoldedBranch local;
  const field::FoldedBranch* geometry = folded_geometry();
  if (geometry == nullptr) {
    local.Update(*field_, field::kGeometryBranch);
    geometry = &local;
  }
  // Pixels without a guide depth sample around the current mesh (Embree).
  geometry::RayHits mesh_hits;
  if (surface_guide_ != nullptr) surface_guide_->CastCamera(K, T_W_C, &mesh_hits);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, num_pixels, 64), [&](const tbb::blocked_range<int>& pr) {
        FieldWorkspace& ws = field::ThreadLocalWorkspace();
        float t[kMaxTile], sdf[kMaxTile], rgb[3 * kMaxTile], grasp[kMaxTile], w[kMaxTile];
        Vec3f pts[kMaxTile];
        for (int p = pr.begin(); p != pr.end(); ++p) {
          const int u = p % K.width, v = p / K.width;
          const render::Ray ray = render::PixelRay(K, T_W_C, u, v);
          float t0, t1;
          if (!render::IntersectBox(ray.origin, ray.direction, box, &t0, &t1)) continue;
          float D = guide ? guide->at(u, v) : 0.0f;
          if (!(D > 0) && !mesh_hits.t.empty() && mesh_hits.hit(p) && mesh_hits.t[p] >= t0 &&
              mesh_hits.t[p] <= t1) {
            D = mesh_hits.t[p];
          }
          if (D > 0) {
            render::GuidedRaySamples(t0, t1, D, ns, nf, tau, nullptr, absl::MakeSpan(t, spr));
          } else {
            // Coarse TSDF pass, then importance samples where the weights are.
            float coarse[kMaxTile];
            render::EvenSamples(t0, t1, absl::MakeSpan(coarse, ns));
            for (int i = 0; i < ns; ++i) pts[i] = ray.origin + coarse[i] * ray.direction;
            geometry->Evaluate(absl::MakeConstSpan(pts, ns), absl::MakeSpan(sdf, ns));
            render::RenderRay(absl::MakeConstSpan(coarse, ns), absl::MakeConstSpan(sdf, ns), {}, {},
                              field_->beta(), spacing, absl::MakeSpan(w, ns));
            float fine[kMaxTile];
            render::ImportanceSamples(absl::MakeConstSpan(coarse, ns), absl::MakeConstSpan(w, ns),
                                      nullptr, absl::MakeSpan(fine, nf));
            render::MergeSorted(absl::MakeConstSpan(coarse, ns), absl::MakeConstSpan(fine, nf),
                                absl::MakeSpan(t, spr));
          }
          for (int i = 0; i < spr; ++i) pts[i] = ray.origin + t[i] * ray.direction;
          geometry->Evaluate(absl::MakeConstSpan(pts, spr), absl::MakeSpan(sdf, spr));
          render::RenderRay(absl::MakeConstSpan(t, spr), absl::MakeConstSpan(sdf, spr), {}, {},
                            field_->beta(), spacing, absl::MakeSpan(w, spr));
          // Colour and graspness where the weight can matter, as in training
          // (MapperConfig::head_weight_threshold); the others count as 0.
          int sel[kMaxTile], m = 0;
          Vec3f sel_pts[kMaxTile];
          for (int i = 0; i < spr; ++i) {
            if (thr <= 0 || w[i] >= thr) {
              sel[m] = i;
              sel_pts[m++] = pts[i];
            }
          }
          std::fill(rgb, rgb + 3 * spr, 0.0f);
          std::fill(grasp, grasp + spr, 0.0f);
          if (m > 0) {
            float sel_rgb[3 * kMaxTile], sel_grasp[kMaxTile];
            field_->Forward(absl::MakeConstSpan(sel_pts, m), field::kColor | field::kGraspness, ws,
                            {{}, absl::MakeSpan(sel_rgb, 3 * m), absl::MakeSpan(sel_grasp, m)});
            for (int j = 0; j < m; ++j) {
              for (int c = 0; c < 3; ++c) rgb[3 * sel[j] + c] = sel_rgb[3 * j + c];
              grasp[sel[j]] = sel_grasp[j];
            }
          }
          const render::RayRender rr = render::CompositeRay(
              absl::MakeConstSpan(t, spr), absl::MakeConstSpan(w, spr),
              absl::MakeConstSpan(rgb, 3 * spr), absl::MakeConstSpan(grasp, spr));
          out.depth_m.at(u, v) = rr.depth;
          for (int c = 0; c < 3; ++c) out.rgb.at(u, v, c) = rr.rgb[c];
          out.graspness.at(u, v) = rr.graspness;
          out.weight_sum.at(u, v) = rr.weight_sum;
          out.surface_depth_m.at(u, v) = internal::NearestSurfaceCrossing(t, sdf, spr, rr.depth);
        }
      });
  return out;
}

}  // namespace ngf::mapping
