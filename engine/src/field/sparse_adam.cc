#include "ngf/field/sparse_adam.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <vector>

#include "field/kernels/field_kernels.h"
#include "ngf/core/status.h"

namespace ngf::field {

const char* ParamGroupName(int group) {
  switch (group) {
    case kGeometryPlanesGroup:
      return "geometry_planes";
    case kAppearancePlanesGroup:
      return "appearance_planes";
    case kGraspnessPlanesGroup:
      return "graspness_planes";
    case kDecodersGroup:
      return "decoders";
    case kGraspDecoderGroup:
      return "grasp_decoder";
  }
  return "unknown";
}

absl::Status AdamOptions::Validate() const {
  for (int g = 0; g < kNumParamGroups; ++g) {
    if (!std::isfinite(lr[g]) || lr[g] < 0) {
      return InvalidArgument("AdamOptions.lr[", ParamGroupName(g), "]=", lr[g],
                             ": must be finite and >= 0");
    }
  }
  if (!(beta1 >= 0 && beta1 < 1)) {
    return InvalidArgument("AdamOptions.beta1=", beta1, ": must be in [0, 1)");
  }
  if (!(beta2 >= 0 && beta2 < 1)) {
    return InvalidArgument("AdamOptions.beta2=", beta2, ": must be in [0, 1)");
  }
  if (!std::isfinite(eps) || !(eps > 0)) {
    return InvalidArgument("AdamOptions.eps=", eps, ": must be finite and > 0");
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// AdamState

struct AdamState::Buffer {
  explicit Buffer(size_t count) : n(count) { Allocate(); }
  ~Buffer() { detail::FreeZeroed(p, n * sizeof(float)); }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  void Allocate() { p = static_cast<float*>(detail::AllocateZeroed(n * sizeof(float))); }
  // Fresh zero pages rather than memset, so a reset state is not resident.
  void Zero() {
    detail::FreeZeroed(p, n * sizeof(float));
    p = nullptr;
    Allocate();
  }
  absl::Span<float> span() { return absl::Span<float>(p, n); }
  absl::Span<const float> span() const { return absl::Span<const float>(p, n); }
  size_t n;
  float* p = nullptr;
};

AdamState::AdamState(const NeuralGraspnessField& field) {
  for (int b = 0; b < kNumBranches; ++b) {
    plane_m_[b] = std::make_unique<Buffer>(field.planes(b).num_values());
    plane_v_[b] = std::make_unique<Buffer>(field.planes(b).num_values());
    decoder_m_[b] = std::make_unique<Buffer>(field.decoder(b).num_params());
    decoder_v_[b] = std::make_unique<Buffer>(field.decoder(b).num_params());
  }
}
AdamState::~AdamState() = default;
AdamState::AdamState(AdamState&&) noexcept = default;
AdamState& AdamState::operator=(AdamState&&) noexcept = default;

void AdamState::Reset() {
  for (int b = 0; b < kNumBranches; ++b) {
    plane_m_[b]->Zero();
    plane_v_[b]->Zero();
    decoder_m_[b]->Zero();
    decoder_v_[b]->Zero();
  }
  beta_m_ = beta_v_ = 0;
  step_.fill(0);
}

absl::Span<float> AdamState::plane_m(int b) { return plane_m_[b]->span(); }
absl::Span<float> AdamState::plane_v(int b) { return plane_v_[b]->span(); }
absl::Span<float> AdamState::decoder_m(int b) { return decoder_m_[b]->span(); }
absl::Span<float> AdamState::decoder_v(int b) { return decoder_v_[b]->span(); }
absl::Span<const float> AdamState::plane_m(int b) const { return plane_m_[b]->span(); }
absl::Span<const float> AdamState::plane_v(int b) const { return plane_v_[b]->span(); }
absl::Span<const float> AdamState::decoder_m(int b) const { return decoder_m_[b]->span(); }
absl::Span<const float> AdamState::decoder_v(int b) const { return decoder_v_[b]->span(); }

// ---------------------------------------------------------------------------------------------
// The update

namespace {

using Consts = internal::AdamConsts;

Consts MakeConsts(const AdamOptions& o, int group, int64_t t) {
  const double bc1 = 1.0 - std::pow(static_cast<double>(o.beta1), static_cast<double>(t));
  const double bc2 = 1.0 - std::pow(static_cast<double>(o.beta2), static_cast<double>(t));
  return {o.beta1, o.beta2, o.eps, static_cast<float>(o.lr[group] / bc1),
          static_cast<float>(std::sqrt(bc2))};
}

// The per-element update (the header's formula), for the decoders and β; the plane kernels
// compute the same operations, vectorised.
inline void Update(float& p, float& m, float& v, float g, const Consts& k) {
  m = k.beta1 * m + (1.0f - k.beta1) * g;
  v = k.beta2 * v + (1.0f - k.beta2) * (g * g);
  const float denom = std::sqrt(v) / k.sqrt_bc2 + k.eps;
  p -= k.step_size * (m / denom);
}

// Starts the step of every active group; returns which groups are active.
std::array<bool, kNumParamGroups> BeginStep(const AdamOptions& o, AdamState& s,
                                            std::array<Consts, kNumParamGroups>* consts) {
  std::array<bool, kNumParamGroups> active{};
  for (int g = 0; g < kNumParamGroups; ++g) {
    active[g] = o.lr[g] > 0;
    if (active[g]) (*consts)[g] = MakeConsts(o, g, ++s.step(g));
  }
  return active;
}

void UpdateDense(absl::Span<float> p, absl::Span<float> m, absl::Span<float> v,
                 absl::Span<const float> g, const Consts& k) {
  for (size_t i = 0; i < p.size(); ++i) Update(p[i], m[i], v[i], g.empty() ? 0.0f : g[i], k);
}

}  // namespace

absl::StatusOr<SparseAdam> SparseAdam::Create(const NeuralGraspnessField& field,
                                              const AdamOptions& options) {
  NGF_RETURN_IF_ERROR(options.Validate());
  return SparseAdam(field, options);
}

absl::Status SparseAdam::set_lr(int group, float lr) {
  if (group < 0 || group >= kNumParamGroups) {
    return InvalidArgument("SparseAdam::set_lr: group ", group, " out of range [0, ",
                           kNumParamGroups, ")");
  }
  AdamOptions o = options_;
  o.lr[group] = lr;
  return set_options(o);
}

absl::Status SparseAdam::set_options(const AdamOptions& options) {
  NGF_RETURN_IF_ERROR(options.Validate());
  options_ = options;
  return absl::OkStatus();
}

void SparseAdam::Step(const FieldGradients& grads, NeuralGraspnessField* field) {
  std::array<Consts, kNumParamGroups> k{};
  const std::array<bool, kNumParamGroups> active = BeginStep(options_, state_, &k);
  for (int b = 0; b < kNumBranches; ++b) {
    const int group = PlaneGroup(b);
    if (!active[group]) continue;
    if (grads.touched_texels(b).empty()) continue;
    // In texel order: the four texel-major arrays are walked forwards (about half the texels of
    // a set are touched per mapping iteration, so this is close to streaming).
    std::vector<uint32_t>& touched = sorted_texels_;
    grads.SortedTouchedTexels(b, &touched);
    float* p = field->planes(b).data().data();
    float* m = state_.plane_m(b).data();
    float* v = state_.plane_v(b).data();
    const float* g = grads.touched_plane_grad(b);
    const Consts kg = k[group];
    const internal::AdamKernels& kernels = internal::ActiveAdamKernels();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, touched.size(), 2048),
                      [&](const tbb::blocked_range<size_t>& r) {
                        kernels.update_list(touched.data() + r.begin(), r.size(), p, m, v, g, kg);
                      });
  }
  for (int b = 0; b < kNumBranches; ++b) {
    const int group = DecoderGroup(b);
    if (!active[group]) continue;
    UpdateDense(field->decoder(b).params(), state_.decoder_m(b), state_.decoder_v(b),
                grads.decoder_grad(b), k[group]);
  }
  if (active[kDecodersGroup]) {
    Update(field->beta(), state_.beta_m(), state_.beta_v(), grads.beta_grad(), k[kDecodersGroup]);
  }
}

void SparseAdam::StepAndClear(absl::Span<FieldGradients* const> parts,
                              NeuralGraspnessField* field) {
  std::array<Consts, kNumParamGroups> k{};
  const std::array<bool, kNumParamGroups> active = BeginStep(options_, state_, &k);
  const std::vector<const FieldGradients*> cparts(parts.begin(), parts.end());
  for (int b = 0; b < kNumBranches; ++b) {
    const int group = PlaneGroup(b);
    if (!active[group]) continue;
    std::vector<internal::StampedGrad> views;
    for (const FieldGradients* g : cparts) {
      if (g->touched_texels(b).empty()) continue;
      const FieldGradients::TouchedView view = g->touched_view(b);
      views.push_back({view.stamp, view.grad, view.epoch});
    }
    if (views.empty()) continue;
    float* p = field->planes(b).data().data();
    float* m = state_.plane_m(b).data();
    float* v = state_.plane_v(b).data();
    const Consts kg = k[group];
    // Texel ranges in parallel; each task finds the touched texels of its range from the parts'
    // stamps and updates them in increasing order — no sorted list, no serial pass.
    const internal::AdamKernels& kernels = internal::ActiveAdamKernels();
    const uint32_t num_texels = field->planes(b).num_texels();
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, num_texels, 4096),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                        kernels.update_range(views.data(), static_cast<int>(views.size()),
                                             r.begin(), r.end(), p, m, v, kg);
                      });
  }
  // Decoders and β from the parts' sums, formed as Reduce forms them (0 + part 0 + part 1 …).
  for (int b = 0; b < kNumBranches; ++b) {
    const int group = DecoderGroup(b);
    if (!active[group]) continue;
    std::vector<float> sum(field->decoder(b).num_params(), 0.0f);
    for (const FieldGradients* g : cparts) {
      for (size_t i = 0; i < sum.size(); ++i) sum[i] += g->decoder_grad(b)[i];
    }
    UpdateDense(field->decoder(b).params(), state_.decoder_m(b), state_.decoder_v(b), sum,
                k[group]);
  }
  if (active[kDecodersGroup]) {
    float beta_grad = 0;
    for (const FieldGradients* g : cparts) beta_grad += g->beta_grad();
    Update(field->beta(), state_.beta_m(), state_.beta_v(), beta_grad, k[kDecodersGroup]);
  }
  for (FieldGradients* g : parts) g->Clear();
}

}  // namespace ngf::field
