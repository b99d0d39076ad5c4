// The Neural Graspness Field (DESIGN §4): three tri-plane feature sets (geometry, appearance,
// graspness), three decoders and the learnable density sharpness β, with a hand-written
// forward and backward pass on CPU.
//
// Heads (post-activation outputs, per sample):
//   kGeometry  — geometry planes + TSDF decoder, tanh: s ∈ (−1, 1), a TSDF in units of the
//                truncation τ, positive in free space.
//   kColor     — appearance planes + colour decoder, sigmoid: rgb ∈ (0, 1)³.
//   kGraspness — graspness planes + graspness decoder, no activation (trained towards [0, 1]).
// The density σ = β·sigmoid(−β·s) is computed by the renderer; the field only stores β and
// FieldGradients carries dL/dβ, which the renderer accumulates.
//
// Using it (one thread):
//   FieldWorkspace ws;  FieldGradients grads(field);
//   for each tile of ≤ kMaxTile samples:
//     field.Forward(points_W, kGeometry | kColor, ws, {sdf, rgb, {}});
//     ... render, loss, dL/dsdf, dL/drgb ...
//     field.Backward(ws, {dsdf, drgb, {}}, &grads);
//   adam.Step(grads, &field);  grads.Clear();
// With TBB: one FieldWorkspace and one FieldGradients per task slot (never share them between
// concurrent tasks), then Reduce(parts, &total). BatchContext + ForwardBatch / BackwardBatch do
// exactly this for an arbitrary number of points.
//
// Thread safety: const member functions of NeuralGraspnessField may run concurrently (Forward
// and Backward only read the field). Mutating the field (Adam, load) must not overlap them.
// A FieldWorkspace or FieldGradients is used by one thread at a time.
#ifndef NGF_FIELD_FIELD_H_
#define NGF_FIELD_FIELD_H_

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/cpu.h"
#include "ngf/core/types.h"
#include "ngf/field/feature_planes.h"
#include "ngf/field/field_config.h"
#include "ngf/field/layout.h"
#include "ngf/field/mlp.h"

namespace ngf::field {

// A branch = one plane set + its decoder. Branch b serves the head with bit (1 << b).
enum Branch : int { kGeometryBranch = 0, kAppearanceBranch = 1, kGraspnessBranch = 2 };
inline constexpr int kNumBranches = 3;
const char* BranchName(int branch);  // "geometry", "appearance", "graspness"

// The ISA of the kernels the field runs now (Forward, Backward, FieldGradients, FoldedBranch,
// SparseAdam): ngf::ActiveIsa() when this build has its kernels.
Isa KernelIsa();

// Bitmask of heads.
using HeadMask = uint32_t;
inline constexpr HeadMask kGeometry = 1u << kGeometryBranch;
inline constexpr HeadMask kColor = 1u << kAppearanceBranch;
inline constexpr HeadMask kGraspness = 1u << kGraspnessBranch;
inline constexpr HeadMask kAllHeads = kGeometry | kColor | kGraspness;
// Output values per sample of each branch's head: 1 (sdf), 3 (rgb), 1 (graspness).
constexpr int HeadDim(int branch) { return branch == kAppearanceBranch ? 3 : 1; }

// kMaxTile (most samples one Forward/Backward call takes): layout.h.

// Output arrays of a tile or batch of n samples (structure of arrays): sdf[n], rgb[3n]
// (r, g, b of sample i at 3i, 3i+1, 3i+2), grasp[n]. An empty span means "not wanted".
struct FieldOutputs {
  absl::Span<float> sdf;
  absl::Span<float> rgb;
  absl::Span<float> grasp;
};
// dL/d(output) in the same layout (with respect to the post-activation values). An empty span
// means "no gradient for this head": its branch is skipped in Backward.
struct FieldOutputGrads {
  absl::Span<const float> sdf;
  absl::Span<const float> rgb;
  absl::Span<const float> grasp;
};

// Per-thread scratch of one tile: what Forward computes and Backward needs (texel indices and
// bilinear weights, features, hidden activations, outputs), for up to kMaxTile samples. About
// 210 KB, allocated once at construction; Forward and Backward use no other scratch memory.
// Impl is internal to the field kernels.
class FieldWorkspace {
 public:
  FieldWorkspace();
  ~FieldWorkspace();
  FieldWorkspace(FieldWorkspace&&) noexcept;
  FieldWorkspace& operator=(FieldWorkspace&&) noexcept;

  int size() const;        // samples of the last Forward
  HeadMask heads() const;  // heads of the last Forward

  // Keeps only the samples `keep` (strictly increasing indices < size()) of the
  // last Forward, renumbered 0..keep.size()−1 in that order: a Backward then
  // gives exactly what Forward + Backward on those points alone would. Lets a
  // caller skip the backward of samples whose output gradient is negligible.
  void Compact(absl::Span<const int> keep);

  struct Impl;
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// A FieldWorkspace owned by the calling thread, created on first use and kept
// for the thread's lifetime: for code that runs Forward from many short TBB
// tasks (rendering, marching cubes) and would otherwise allocate ~210 KB per
// task. Use it only between a Forward and its Backward inside one task, with
// no TBB wait in between (a wait could run another task on this thread that
// uses the same workspace).
FieldWorkspace& ThreadLocalWorkspace();

class NeuralGraspnessField;

// Gradient accumulators with the field's shapes. Plane gradients are dense per set (texel-major
// like FeaturePlanes), allocated zeroed (lazily committed pages, see detail::AllocateZeroed) the
// first time a branch receives gradients, plus a list of touched texels in first-touch order and
// per-texel epoch stamps: Clear is O(1) for the planes (a texel's stale accumulators are zeroed
// when it is next touched), Add and the sparse Adam step cost O(touched texels). Decoder
// gradients use the Mlp parameter layout. Not thread-safe: one object per thread or task slot
// (this includes the const plane_grad, which zeroes stale texels).
class FieldGradients {
 public:
  explicit FieldGradients(const NeuralGraspnessField& field);
  ~FieldGradients();
  FieldGradients(FieldGradients&&) noexcept;
  FieldGradients& operator=(FieldGradients&&) noexcept;

  // Zeroes everything (O(1) for the planes: starts a new epoch); keeps the allocations.
  void Clear();
  // this += other (same field shapes), O(other's touched texels).
  void Add(const FieldGradients& other);

  // Set-wide indices of the texels with gradients since the last Clear, in first-touch order:
  // all four bilinear corners of every sample's planes, including a corner whose weight is
  // exactly 0 (at the far border the lower corner gets weight 0, the upper weight 1).
  absl::Span<const uint32_t> touched_texels(int branch) const;
  bool touched(int branch, uint32_t texel) const;
  // The same texels as touched_texels, in increasing order (so a pass over them walks the
  // texel-major arrays forwards), written to *out. O(num_texels) (a scan of one byte per texel).
  void SortedTouchedTexels(int branch, std::vector<uint32_t>* out) const;
  // A cheap per-texel view of a branch's touched set (valid until the next mutation): touched(t)
  // as touched(branch, t), and the accumulators of a touched texel.
  struct TouchedView {
    const uint8_t* stamp = nullptr;  // null: the branch never received gradients
    const float* grad = nullptr;
    uint8_t epoch = 0;
    bool touched(uint32_t t) const { return stamp != nullptr && stamp[t] == epoch; }
    const float* texel(uint32_t t) const { return grad + static_cast<size_t>(t) * kChannels; }
  };
  TouchedView touched_view(int branch) const;
  // The dense plane gradient (num_texels × kChannels) or an empty span if the branch never
  // received gradients (all zero). O(num_texels) (zeroes the texels touched before the last
  // Clear); for tests and dense code.
  absl::Span<const float> plane_grad(int branch) const;
  // The same storage without that pass: only the kChannels values of the touched texels
  // (touched_texels) are defined, at touched_plane_grad(b) + texel·kChannels. Null if the
  // branch never received gradients. For the sparse optimiser.
  const float* touched_plane_grad(int branch) const;
  // Marks `texel` touched and returns its kChannels accumulators (allocates the branch's dense
  // buffer on first use). For the kernels and for tests.
  float* TouchTexel(int branch, uint32_t texel);
  uint32_t num_texels(int branch) const { return num_texels_[branch]; }

  absl::Span<float> decoder_grad(int branch) { return absl::MakeSpan(decoder_[branch]); }
  absl::Span<const float> decoder_grad(int branch) const { return decoder_[branch]; }
  // dL/dβ, accumulated by the renderer.
  float& beta_grad() { return beta_grad_; }
  float beta_grad() const { return beta_grad_; }

 private:
  friend class NeuralGraspnessField;
  friend void Reduce(absl::Span<FieldGradients* const> parts, FieldGradients* out);
  struct PlaneGrad;
  PlaneGrad& EnsureAllocated(int branch);
  // Adds other's plane gradients of `branch`; with clear_other, also clears them (and may then
  // swap storage with `other` instead of adding, when this holds none).
  void AddPlanes(int branch, FieldGradients& other, bool clear_other);

  std::array<uint32_t, kNumBranches> num_texels_{};
  std::array<std::unique_ptr<PlaneGrad>, kNumBranches> planes_;
  std::array<std::vector<float>, kNumBranches> decoder_;
  float beta_grad_ = 0;
};

// Adds every part into *out in the given order and clears the parts. `out` must not be one of
// the parts. Deterministic: the result depends only on the parts and their order. Cost
// O(touched texels of the parts); a part added to a branch where *out has no touched texels
// (e.g. the first part after out->Clear()) costs O(1): the two swap their storage.
void Reduce(absl::Span<FieldGradients* const> parts, FieldGradients* out);
// (ngf::reference::ReduceReference, in the test-support library, is the plain texel-by-texel
// version that the tests compare Reduce with.)

class NeuralGraspnessField {
 public:
  // Validates `config`, allocates the planes (N(0, init_std²)) and decoders (PyTorch default),
  // β = beta_init. Deterministic given config.seed.
  static absl::StatusOr<NeuralGraspnessField> Create(const FieldConfig& config);

  const FieldConfig& config() const { return config_; }
  // The enlarged box of FieldConfig::EnlargedBounds(), in W.
  const Bounds3f& bounds_W() const { return bounds_W_; }

  FeaturePlanes& planes(int branch) { return planes_[branch]; }
  const FeaturePlanes& planes(int branch) const { return planes_[branch]; }
  Mlp& decoder(int branch) { return decoders_[branch]; }
  const Mlp& decoder(int branch) const { return decoders_[branch]; }
  float& beta() { return beta_; }
  float beta() const { return beta_; }
  // Every learnable float (planes, decoders, β).
  size_t num_params() const;

  // Evaluates `heads` at points_W (n = points_W.size() ≤ kMaxTile, metres in W; any point, those
  // outside the box read clamped border features, NaN coordinates read texel 0) and keeps what
  // Backward needs in `ws`. Writes the requested outputs (post-activation) for the heads in the
  // mask whose spans are non-empty; a non-empty span must hold n (sdf, grasp) or 3n (rgb)
  // floats. Never allocates. Cost: about 0.06 µs per sample and head on one core (AVX-512).
  // Runs the kernels of ngf::ActiveIsa() (ngf/core/cpu.h); so does Backward.
  void Forward(absl::Span<const Vec3f> points_W, HeadMask heads, FieldWorkspace& ws,
               FieldOutputs out) const;

  // Back-propagates dL/d(outputs) of the last Forward on `ws` and *adds* dL/d(parameters) into
  // `out`: plane texels (touched list updated), decoder weights and biases. Heads not in the
  // Forward mask or with empty gradient spans are skipped. Must follow Forward on the same `ws`
  // with the field unchanged in between (it uses `ws` for scratch too, so a second Backward on
  // the same Forward is allowed). Does not touch beta_grad. Allocates nothing, except a branch's
  // dense buffer in `out` the first time that object receives gradients for the branch.
  void Backward(FieldWorkspace& ws, FieldOutputGrads grads, FieldGradients* out) const;

 private:
  NeuralGraspnessField() = default;

  FieldConfig config_;
  Bounds3f bounds_W_;
  std::array<FeaturePlanes, kNumBranches> planes_;
  // The planes' initial values (seeded_planes.h), kept alive so that saving the state (which
  // leaves them out) and creating another field of this config need not draw them again.
  std::array<std::shared_ptr<const FeaturePlanes>, kNumBranches> seeded_;
  std::array<Mlp, kNumBranches> decoders_{Mlp(1), Mlp(3), Mlp(1)};
  float beta_ = 10.0f;
};

// Workspaces and gradient accumulators for ForwardBatch / BackwardBatch: one per task slot.
// Keep it across iterations (slot gradient buffers, ≈ 9.5 MB per extra slot and branch used at
// the default resolution, are allocated on first use and reused). Tiles are split statically
// into contiguous runs, one run per slot; slot 0 accumulates straight into the caller's
// FieldGradients and the others are reduced into it in slot order, so results are
// bit-reproducible for a fixed slot count whatever the thread scheduling (and equal to a
// single slot's up to float summation order). Not thread-safe: one batch call at a time per
// context.
class BatchContext {
 public:
  // num_slots ≤ 0: tbb::this_task_arena::max_concurrency().
  explicit BatchContext(const NeuralGraspnessField& field, int num_slots = 0);
  ~BatchContext();
  int num_slots() const;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Forward over any number of points, split into kMaxTile tiles run with TBB. Output spans as in
// Forward (sized n / 3n). InvalidArgument on size mismatches.
absl::Status ForwardBatch(const NeuralGraspnessField& field, absl::Span<const Vec3f> points_W,
                          HeadMask heads, FieldOutputs out, BatchContext* ctx);

// For each tile: Forward (recomputed) then Backward with the tile's slice of `grads`, into the
// slot accumulators; then adds their sum into *out. Gradient spans sized n / 3n or empty.
absl::Status BackwardBatch(const NeuralGraspnessField& field, absl::Span<const Vec3f> points_W,
                           HeadMask heads, FieldOutputGrads grads, BatchContext* ctx,
                           FieldGradients* out);

}  // namespace ngf::field

#endif  // NGF_FIELD_FIELD_H_
