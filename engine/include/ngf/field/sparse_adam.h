// Adam for the field (reference/activengf_eslam.md §2), with the five ActiveNGF parameter
// groups and per-group learning rates. A learning rate of 0 freezes a group: its parameters,
// moments and step counter are left untouched. Plane groups are updated sparsely: only the
// texels touched since the last FieldGradients::Clear (FieldGradients::touched_texels) are
// updated; the moments of the other texels are kept as they are (lazy / "sparse" Adam, as
// torch.optim.SparseAdam). Decoder groups are dense.
//
// Per element, with t the group's step counter after incrementing (bias correction per group,
// so a group that starts training later starts its own count at 1, as PyTorch's per-parameter
// state does):
//   m ← β1·m + (1−β1)·g;  v ← β2·v + (1−β2)·g²;
//   p ← p − (lr / (1−β1^t)) · m / (√v / √(1−β2^t) + ε)
// in float, with the bias corrections computed in double (the PyTorch formulation). Planes
// are updated one texel (kChannels values) at a time by the kernels of ngf::ActiveIsa(), which
// use the same correctly rounded operations (no FMA), so every ISA agrees bit for bit with the
// per-element formula (ngf::reference::DenseAdamReference, in the test-support library, runs it
// on every parameter).
//
// Moments are zero-initialised on lazily committed pages (detail::AllocateZeroed), so regions
// never touched cost no resident memory (at 2 MiB granularity with huge pages).
// Not thread-safe; Step parallelises internally with TBB (results do not depend on threads).
#ifndef NGF_FIELD_SPARSE_ADAM_H_
#define NGF_FIELD_SPARSE_ADAM_H_

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/field/field.h"

namespace ngf::field {

enum ParamGroup : int {
  kGeometryPlanesGroup = 0,    // geometry planes
  kAppearancePlanesGroup = 1,  // appearance planes
  kGraspnessPlanesGroup = 2,   // graspness planes
  kDecodersGroup = 3,          // TSDF + colour decoders and β
  kGraspDecoderGroup = 4,      // graspness decoder
};
inline constexpr int kNumParamGroups = 5;
const char* ParamGroupName(int group);
// The plane group of a branch.
constexpr int PlaneGroup(int branch) { return branch; }
// The decoder group of a branch.
constexpr int DecoderGroup(int branch) {
  return branch == kGraspnessBranch ? kGraspDecoderGroup : kDecodersGroup;
}

struct AdamOptions {
  // Per group; DESIGN §4 defaults (planes 0.005, decoders 0.001). 0 freezes the group.
  std::array<float, kNumParamGroups> lr = {0.005f, 0.005f, 0.005f, 0.001f, 0.001f};
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
  // InvalidArgument naming the field: lr ≥ 0 finite, 0 ≤ beta < 1, eps > 0.
  absl::Status Validate() const;
};

// The moments of all parameters, laid out like the parameters (planes texel-major, decoders in
// the Mlp layout, β a scalar). Shared by SparseAdam and DenseAdamReference.
class AdamState {
 public:
  explicit AdamState(const NeuralGraspnessField& field);
  ~AdamState();
  AdamState(AdamState&&) noexcept;
  AdamState& operator=(AdamState&&) noexcept;

  void Reset();  // zero moments and step counters
  absl::Span<float> plane_m(int branch);
  absl::Span<float> plane_v(int branch);
  absl::Span<float> decoder_m(int branch);
  absl::Span<float> decoder_v(int branch);
  absl::Span<const float> plane_m(int branch) const;
  absl::Span<const float> plane_v(int branch) const;
  absl::Span<const float> decoder_m(int branch) const;
  absl::Span<const float> decoder_v(int branch) const;
  float& beta_m() { return beta_m_; }
  float& beta_v() { return beta_v_; }
  float beta_m() const { return beta_m_; }
  float beta_v() const { return beta_v_; }
  int64_t& step(int group) { return step_[group]; }
  int64_t step(int group) const { return step_[group]; }

 private:
  struct Buffer;
  std::array<std::unique_ptr<Buffer>, kNumBranches> plane_m_, plane_v_;
  std::array<std::unique_ptr<Buffer>, kNumBranches> decoder_m_, decoder_v_;
  float beta_m_ = 0, beta_v_ = 0;
  std::array<int64_t, kNumParamGroups> step_{};
};

class SparseAdam {
 public:
  // Moments sized for `field` (the same field, or one with the same config, must be passed to
  // Step). InvalidArgument if `options` do not validate.
  static absl::StatusOr<SparseAdam> Create(const NeuralGraspnessField& field,
                                           const AdamOptions& options = {});

  const AdamOptions& options() const { return options_; }
  // InvalidArgument (naming the group and value) unless lr is finite and ≥ 0.
  absl::Status set_lr(int group, float lr);
  absl::Status set_options(const AdamOptions& options);

  // One Adam step of every active group (lr > 0) from `grads`, updating `field` in place.
  void Step(const FieldGradients& grads, NeuralGraspnessField* field);
  // The same as `total.Clear(); Reduce(parts, &total); Step(total, field);` (the same parameters
  // bit for bit; a moment can differ only in the sign of a zero) and leaves the parts cleared,
  // but in one pass over the touched texels: each part's accumulators are summed where they are
  // read, and no total is written and read back. The touched texels are found per texel range
  // in parallel from the parts' stamps (no sorted list, no serial pass, 8–32 stamps per
  // instruction by ISA); cost O(num_texels × parts) for the scan plus O(touched texels) for the
  // update.
  void StepAndClear(absl::Span<FieldGradients* const> parts, NeuralGraspnessField* field);
  // Zero moments and step counters (ActiveNGF recreates Adam for every view).
  void Reset() { state_.Reset(); }

  int64_t step(int group) const { return state_.step(group); }
  AdamState& state() { return state_; }
  const AdamState& state() const { return state_; }

 private:
  SparseAdam(const NeuralGraspnessField& field, const AdamOptions& options)
      : options_(options), state_(field) {}
  AdamOptions options_;
  AdamState state_;
  std::vector<uint32_t> sorted_texels_;  // Step's scratch
};

}  // namespace ngf::field

#endif  // NGF_FIELD_SPARSE_ADAM_H_
