// The online mapper: trains the Neural Graspness Field from every observed
// RGB-D view (paper §3.2, DESIGN §3–§4, activengf_eslam.md §2).
//
// Observe(frame, graspness target):
//  1. validates the frame (size vs intrinsics, finite rigid pose, some valid
//     depth, some depth inside the field bounds) and the graspness target
//     (size, values in [0, 1]) — on error nothing changes;
//  2. appends it as a compact keyframe (keyframes.h: uint16 depth and target,
//     no labels) and selects the window;
//  3. phase A (geometry + colour): iterations × rays_per_iteration rays drawn
//     evenly from the window's frames (pixels uniform with replacement; rays
//     whose measured depth lies beyond the box are dropped). A ray with depth D
//     gets n_stratified samples on [box entry, min(1.2·D, box exit)] plus
//     n_surface samples on D ± 1.5τ, merged and perturbed; a ray without
//     depth gets n_stratified + n_surface stratified samples over the box.
//     Loss: ESLAM free-space / SDF-centre / SDF-tail + depth + colour
//     (render/losses.h). Learning rates ×first_view_lr_factor on the first view;
//  4. phase B (graspness, geometry frozen): the same rays and sampling, loss
//     w_graspness·mean((ĝ − g)²) with g the target at the ray's pixel (0 where
//     the frame has no depth); only the graspness planes and decoder update.
// Iterations: first view first_view_iterations per phase, later views
// iterations_per_phase per phase. One SparseAdam carries its moments across
// views (DESIGN §4; the released code recreates Adam per step).
// Rays and samples are drawn 10 iterations at a time in parallel, each
// iteration from its own RNG stream (one draw of the mapper's RNG); phase B
// evaluates the frozen geometry through folded_geometry().
// Deterministic for a fixed seed and thread count (static tile partition,
// ordered gradient reduction).
#ifndef NGF_MAPPING_MAPPER_H_
#define NGF_MAPPING_MAPPER_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/image.h"
#include "ngf/core/random.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/field/field.h"
#include "ngf/field/folded_branch.h"
#include "ngf/field/sparse_adam.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/mapping/keyframes.h"
#include "ngf/render/losses.h"

namespace ngf::mapping {

struct MapperConfig {
  field::FieldConfig field;
  float truncation_m = 0.04f;
  int n_stratified = 32;
  int n_surface = 8;
  int rays_per_iteration = 1000;
  int first_view_iterations = 100;
  int iterations_per_phase = 50;
  float first_view_lr_factor = 5.0f;
  float plane_lr = 0.005f;
  float decoder_lr = 0.001f;
  render::LossWeights weights;
  int max_window_random = 9;
  // Colour (phase A) and graspness (phase B) are evaluated, and back-propagated,
  // only at samples whose rendering weight w_i is ≥ this; the others count as
  // 0. A skipped sample changes the rendered colour / graspness by at most
  // w_i·|value| and its own gradient is w_i·dL/dvalue, so the error is bounded
  // by the threshold per sample. Geometry and the SDF losses are evaluated at
  // every sample (their backward may be skipped, see geometry_backward_skip).
  // 0 = evaluate every sample (exact).
  float head_weight_threshold = 1e-3f;
  // Rendering α: true (default) = α_i = 1 − exp(−σ_i·δ_i/τ) with δ_i the
  // sample's cell length (render::RenderRay), whose termination density on a
  // linear TSDF is the logistic one centred on the zero level; false = ESLAM's
  // α_i = 1 − exp(−σ_i), which ignores the spacing and so stops rays
  // ≈ τ·ln(β)/β (≈ 9 mm at β = 10) in front of the surface.
  bool spacing_aware_alpha = true;
  // Phase A skips the geometry backward of a sample when its gradient at the
  // TSDF head's pre-tanh output, |dL/ds|·(1 − s²), is below this fraction of
  // the mean over its tile (≈ 1000 samples): the skipped samples together carry
  // less than this fraction of the tile's gradient L1 mass. Most skipped
  // samples are saturated free-space ones (s ≈ 1). 0 = exact.
  float geometry_backward_skip = 0.05f;
  // RenderRay's spacing_unit for this config: τ, or 0 for ESLAM's α.
  float spacing_unit() const { return spacing_aware_alpha ? truncation_m : 0.0f; }
  bool train_graspness = true;
  // Free the per-slot gradient buffers at the end of every Observe: they are
  // scratch but keep every page they touched committed (up to 3 sets × 9.4 MB
  // per slot on the GraspNet bounds), so an idle scene holds ≈ 50–60 MB less;
  // the next Observe commits the pages again (page faults).
  bool release_scratch = true;
  // Phase B evaluates the geometry first up to τ behind each ray's guide depth
  // and the samples beyond only where the ray's transmittance there is still
  // ≥ head_weight_threshold: past that, no sample can reach the graspness head,
  // so the result is unchanged (tested) and ≈ 10 % of phase B's geometry
  // evaluations are saved. Only with head_weight_threshold > 0.
  bool phase_b_early_termination = true;
  uint64_t seed = 0;
  int num_slots = 0;  // parallel task slots; 0 = TBB's concurrency
  absl::Status Validate() const;
};

struct PhaseStats {
  int iterations = 0;
  double first_loss = 0, last_loss = 0;
  render::LossTerms last_terms;
  double seconds = 0;
  // Split of `seconds`: ray drawing + sampling (incl. Embree guides), the fused
  // field forward/render/loss/backward over tiles, and the optimiser (ordered
  // reduction of the slot gradients fused with the Adam step).
  double sampling_s = 0, field_s = 0, optimizer_s = 0;
  // Samples through the geometry head (fewer than rays × samples per ray in
  // phase B with phase_b_early_termination), and through the phase's colour or
  // graspness head (those with weight ≥ head_weight_threshold).
  int64_t samples = 0, head_samples = 0;
  // Samples through the geometry backward (phase A; see geometry_backward_skip).
  int64_t backward_samples = 0;
};

struct ObserveStats {
  int keyframe = 0;
  int window_size = 0;
  PhaseStats phase_a, phase_b;
  double fold_s = 0;         // folding the geometry after phase A (Mapper::folded_geometry)
  double target_s = 0;       // the after-geometry target (Observe's after_geometry), if any
  std::string target_error;  // why that target failed ("" when it did not)
  double total_s = 0;
};

// Volume-rendered images of a view (row-major, intrinsics' size).
struct RenderedView {
  DepthImage depth_m;     // Σ w t (0 where the ray misses the box)
  FloatImage rgb;         // 3 channels in [0, 1]
  FloatImage graspness;   // Σ w g
  FloatImage weight_sum;  // Σ w
  // Depth of the field's surface: the + → − crossing of the TSDF along the
  // samples nearest the rendered depth, linearly interpolated (0 when none). Volume-rendered depth
  // is biased towards the camera by ≈ τ/β·O(1) (a few mm at β = 10, as in ESLAM); the zero crossing
  // is what the mesh shows.
  DepthImage surface_depth_m;
  // Planner statistics of RenderNearSurface, empty unless NearSurfaceOptions asks for them:
  // render::WeightEntropy and render::VarianceReduction of each pixel's ray (0 where the ray
  // misses the mesh or the box).
  FloatImage weight_entropy;
  FloatImage variance_reduction;
};

// Sampling and statistics of Mapper::RenderNearSurface.
struct NearSurfaceOptions {
  int band = 8;           // samples on D ± 1.5τ around the mesh hit D (≥ 2)
  int front_samples = 8;  // evenly spaced from the box entry to the band (≥ 0; ≤ 64 in all)
  bool weight_entropy = false;  // fill RenderedView::weight_entropy
  // When set, RenderedView::variance_reduction is filled with the prior variance β² this gives
  // each sample point (W, > 0); called per ray, from several threads at once, with the samples
  // whose weight reaches the head threshold (the others change no gain by more than w²·β²).
  std::function<void(absl::Span<const Vec3f> points_W, absl::Span<float> variance)> prior_variance;
};

// Sampling of Mapper::RenderSurfaceHits.
struct SurfaceHitOptions {
  static constexpr int kMaxSamples = 8;
  int samples = 2;              // TSDF samples evenly on D ± half_width_m around the hit D, 2–8
  float half_width_m = 0.003f;  // 0.5 mm – 5 cm (the 5 mm mesh is within ≈ 2 mm of the field)
  absl::Status Validate() const;
};

class Mapper {
 public:
  ~Mapper();
  static absl::StatusOr<std::unique_ptr<Mapper>> Create(const MapperConfig& config);

  // Produces a view's graspness target after phase A, from the mapper as it is then (its
  // geometry trained on the view, e.g. by rendering the view's depth).
  using TargetAfterGeometry =
      std::function<absl::StatusOr<FloatImage>(const Mapper& mapper, const RgbdFrame& frame)>;

  // `graspness` may be empty (no graspness training for this view) or the
  // depth's size. Errors name the field and value; the mapper is unchanged then.
  // With `after_geometry`, the view's target is replaced by what it returns after phase A
  // (an empty image: none); if it fails, the view trains without a target and
  // ObserveStats::target_error says why (phase A has run by then).
  absl::StatusOr<ObserveStats> Observe(const RgbdFrame& frame, const FloatImage& graspness,
                                       const TargetAfterGeometry& after_geometry = nullptr);

  // Renders every pixel of a camera. A pixel with a guide depth — its value in
  // `guide_depth` (same size) when > 0, else the hit of its ray on the surface
  // guide mesh — uses the training sampling (stratified + near-surface,
  // render::GuidedRaySamples, unperturbed); others use n_stratified samples,
  // then n_surface importance samples from the TSDF weights. Colour and
  // graspness are evaluated only at the samples whose weight is ≥
  // `head_threshold` (the config's head_weight_threshold when negative, as in
  // training; 0 = every sample, exact): a skipped sample moves a rendered
  // value by at most its weight × |value|. InvalidArgument for invalid
  // intrinsics, a pose that is not finite and rigid, a guide of the wrong
  // size, or a threshold ≥ 1.
  absl::StatusOr<RenderedView> Render(const CameraIntrinsics& K, const SE3& T_W_C,
                                      const DepthImage* guide_depth = nullptr,
                                      float head_threshold = -1.0f) const;

  // The planner's fast render (scene PlanNext): every pixel ray is cast on the surface guide
  // mesh; `options.front_samples` evenly spaced samples from the box entry to the band (what a
  // dense render sees of the field in front of the surface) and `options.band` samples on
  // D ± 1.5τ around the hit D give the TSDF weights; the graspness head runs at the samples whose
  // weight is ≥ the config's head_weight_threshold; the view gets depth_m, graspness, weight_sum
  // and surface_depth_m (the + → − crossing nearest the rendered depth), as Render does; rgb is
  // left empty. Both heads are evaluated through folded branches (folded_geometry(),
  // folded_graspness(), or folds made for the call). Pixels whose ray misses the mesh or the
  // field's box stay 0.
  // FailedPrecondition without a surface guide; InvalidArgument for invalid intrinsics, a pose
  // that is not rigid, band < 2, front_samples < 0 or more than 64 samples. Render (the
  // training sampling: 40 samples, colour too) is its dense reference.
  absl::StatusOr<RenderedView> RenderNearSurface(const CameraIntrinsics& K, const SE3& T_W_C,
                                                 const NearSurfaceOptions& options = {}) const;

  // The planner's lightest render: each pixel ray is cast on the surface guide mesh, the TSDF
  // is evaluated at `options.samples` points on D ± half_width around the hit D, and the
  // field's + → − crossing nearest D (D itself when there is none) is the pixel's depth_m and
  // surface_depth_m; graspness is the graspness head at that point, weight_sum 1 (an opaque
  // surface). No volume rendering: nothing of the field in front of the mesh or where the
  // (culled) mesh has no surface is seen. Pixels whose ray misses the mesh stay 0. Errors as
  // RenderNearSurface's (and SurfaceHitOptions::Validate's).
  absl::StatusOr<RenderedView> RenderSurfaceHits(const CameraIntrinsics& K, const SE3& T_W_C,
                                                 const SurfaceHitOptions& options = {}) const;

  // The released ActiveNGF code's mesh-free candidate render (render_batch_ray_wo_gtdepth;
  // the dense reference of the planner): per ray `uniform` (64) unperturbed samples over the
  // box give the TSDF, the sample with the smallest |s| is the pseudo-surface S, then
  // `resampled` (64) samples evenly on [box entry, min(1.2·S, box exit)] plus `band` (8) on
  // S ± 1.5τ, sorted, are decoded (geometry and graspness at every sample, as the released code
  // decodes every head; colour is not needed) and composited. Fills depth_m, graspness, weight_sum
  // and surface_depth_m as Render does. InvalidArgument for invalid intrinsics, a pose that is not
  // rigid, or counts outside uniform ≥ 2, resampled ≥ 2, band ≥ 2, resampled + band ≤ 192.
  absl::StatusOr<RenderedView> RenderDense(const CameraIntrinsics& K, const SE3& T_W_C,
                                           int uniform = 64, int resampled = 64,
                                           int band = 8) const;

  const field::NeuralGraspnessField& field() const { return *field_; }
  // Mutable access (a scene load) also drops folded_geometry(). Write through
  // the reference right away: a write after a later Observe would leave that
  // Observe's fold stale.
  field::NeuralGraspnessField& mutable_field() {
    folded_current_ = false;
    folded_graspness_current_ = false;
    return *field_;
  }
  // The geometry branch folded (field/folded_branch.h) right after the last
  // phase A: the geometry is frozen from then until the next Observe, so phase
  // B, the mesh refresh and Render evaluate the TSDF through it. Null before
  // the first Observe and after mutable_field().
  const field::FoldedBranch* folded_geometry() const {
    return folded_current_ ? &folded_geometry_ : nullptr;
  }
  // The graspness branch folded at the end of the last Observe (frozen until the next one), for
  // the planner's renders; null before the first Observe and after mutable_field().
  const field::FoldedBranch* folded_graspness() const {
    return folded_graspness_current_ ? &folded_graspness_ : nullptr;
  }
  const field::SparseAdam& adam() const { return *adam_; }
  field::SparseAdam& mutable_adam() { return *adam_; }
  const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  const MapperConfig& config() const { return config_; }
  Rng& rng() { return rng_; }
  const Rng& rng() const { return rng_; }

  // The mesh that guides the sampling of rays without depth (training and
  // Render): Embree surface-guided sampling, DESIGN §4. Usually the latest
  // mesh refresh; null (the default) = stratified / importance sampling.
  void set_surface_guide(std::shared_ptr<const geometry::RayScene> mesh) {
    surface_guide_ = std::move(mesh);
  }
  const std::shared_ptr<const geometry::RayScene>& surface_guide() const { return surface_guide_; }
  // Restores keyframes (for a scene load); the field and Adam are loaded separately.
  void RestoreKeyframes(std::vector<Keyframe> keyframes) { keyframes_ = std::move(keyframes); }

  // Validation used by Observe (exposed for the server and tests).
  absl::Status CheckFrame(const RgbdFrame& frame, const FloatImage& graspness) const;

 private:
  explicit Mapper(const MapperConfig& config);
  PhaseStats RunPhase(const std::vector<int>& window, int iterations, bool graspness_phase);

  MapperConfig config_;
  std::unique_ptr<field::NeuralGraspnessField> field_;
  std::unique_ptr<field::SparseAdam> adam_;
  std::vector<Keyframe> keyframes_;
  Rng rng_;
  std::shared_ptr<const geometry::RayScene> surface_guide_;
  field::FoldedBranch folded_geometry_;  // see folded_geometry()
  bool folded_current_ = false;
  field::FoldedBranch folded_graspness_;  // see folded_graspness()
  bool folded_graspness_current_ = false;
  // Per-slot workspaces and gradient buffers, kept across iterations and views.
  struct TrainBuffers;
  std::unique_ptr<TrainBuffers> train_;
};

}  // namespace ngf::mapping

#endif  // NGF_MAPPING_MAPPER_H_
