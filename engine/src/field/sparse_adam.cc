#include "ngf/field/sparse_adam.h"

#include <immintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <cmath>
#include <cstring>
#include <initializer_list>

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

struct Consts {
  float beta1, beta2, eps;
  float step_size;  // lr / (1 − β1^t)
  float sqrt_bc2;   // √(1 − β2^t)
};

Consts MakeConsts(const AdamOptions& o, int group, int64_t t) {
  const double bc1 = 1.0 - std::pow(static_cast<double>(o.beta1), static_cast<double>(t));
  const double bc2 = 1.0 - std::pow(static_cast<double>(o.beta2), static_cast<double>(t));
  return {o.beta1, o.beta2, o.eps, static_cast<float>(o.lr[group] / bc1),
          static_cast<float>(std::sqrt(bc2))};
}

inline void Update(float& p, float& m, float& v, float g, const Consts& k) {
  m = k.beta1 * m + (1.0f - k.beta1) * g;
  v = k.beta2 * v + (1.0f - k.beta2) * (g * g);
  const float denom = std::sqrt(v) / k.sqrt_bc2 + k.eps;
  p -= k.step_size * (m / denom);
}

// The same update on one texel's kChannels values, vectorised (Eigen evaluates each operation
// separately, so the result may differ from Update in the last bit where the compiler fuses
// a·b + c; SparseAdam and DenseAdamReference both use this for planes).
inline void UpdateTexel(float* p, float* m, float* v, const float* g, const Consts& k) {
  using A = Eigen::Array<float, kChannels, 1>;
  Eigen::Map<A> pa(p), ma(m), va(v);
  Eigen::Map<const A> ga(g);
  ma = k.beta1 * ma + (1.0f - k.beta1) * ga;
  va = k.beta2 * va + (1.0f - k.beta2) * (ga * ga);
  pa -= k.step_size * (ma / (va.sqrt() / k.sqrt_bc2 + k.eps));
}

// Prefetch distance (texels) of the plane updates.
constexpr uint32_t kPrefetchTexels = 4;

// Prefetches one texel's kChannels floats (two 64-byte lines) for writing (kWrite 1) or reading.
template <int kWrite>
inline void PrefetchTexel(const float* t) {
  static_assert(kChannels == 32);
  __builtin_prefetch(t, kWrite, 3);
  __builtin_prefetch(t + 16, kWrite, 3);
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

// Every texel of a plane set (the dense reference), texel by texel.
void UpdatePlanesDense(absl::Span<float> p, absl::Span<float> m, absl::Span<float> v,
                       absl::Span<const float> g, const Consts& k) {
  static const float kZeros[kChannels] = {};
  for (size_t t = 0; t < p.size() / kChannels; ++t) {
    const size_t i = t * kChannels;
    UpdateTexel(&p[i], &m[i], &v[i], g.empty() ? kZeros : &g[i], k);
  }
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
    tbb::parallel_for(tbb::blocked_range<size_t>(0, touched.size(), 2048), [&](const tbb::
                                                                                   blocked_range<
                                                                                       size_t>& r) {
      for (size_t i = r.begin(); i < r.end(); ++i) {
        if (i + kPrefetchTexels < r.end()) {
          const size_t o = size_t{touched[i + kPrefetchTexels]} * kChannels;
          for (const float* a : std::initializer_list<const float*>{p + o, m + o, v + o, g + o}) {
            PrefetchTexel<1>(a);
          }
        }
        const size_t base = static_cast<size_t>(touched[i]) * kChannels;
        UpdateTexel(p + base, m + base, v + base, g + base, kg);
      }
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
    std::vector<FieldGradients::TouchedView> views;
    for (const FieldGradients* g : cparts) {
      if (!g->touched_texels(b).empty()) views.push_back(g->touched_view(b));
    }
    if (views.empty()) continue;
    float* p = field->planes(b).data().data();
    float* m = state_.plane_m(b).data();
    float* v = state_.plane_v(b).data();
    const Consts kg = k[group];
    // Texel ranges in parallel; each task finds the touched texels of its
    // range from the parts' stamps (16 at a time) and updates them in
    // increasing order — no sorted list, no serial pass.
    const uint32_t num_texels = field->planes(b).num_texels();
    tbb::parallel_for(
        tbb::blocked_range<uint32_t>(0, num_texels, 4096),
        [&](const tbb::blocked_range<uint32_t>& r) {
          using A = Eigen::Array<float, kChannels, 1>;
          alignas(64) float g[kChannels];
          Eigen::Map<A> ga(g);
          auto update = [&](uint32_t t) {
            // The parts in order, as Reduce sums them; a part that did not
            // touch t adds zeros (branch-free), which can only change the sign
            // of a zero sum.
            ga.setZero();
            for (const FieldGradients::TouchedView& view : views) {
#if defined(__AVX512F__)
              static_assert(kChannels == 32);
              const __mmask16 mk = static_cast<__mmask16>(-static_cast<int>(view.touched(t)));
              const float* x = view.texel(t);
              _mm512_store_ps(g, _mm512_add_ps(_mm512_load_ps(g), _mm512_maskz_load_ps(mk, x)));
              _mm512_store_ps(
                  g + 16, _mm512_add_ps(_mm512_load_ps(g + 16), _mm512_maskz_load_ps(mk, x + 16)));
#else
              if (view.touched(t)) ga += Eigen::Map<const A>(view.texel(t));
#endif
            }
            const size_t base = static_cast<size_t>(t) * kChannels;
            UpdateTexel(p + base, m + base, v + base, g, kg);
          };
          // The touched texels of a chunk of the range in a local list, then the
          // updates with the next texels' lines prefetched (the hardware
          // prefetcher does not follow the sparse pattern over four arrays).
          constexpr uint32_t kChunk = 2048;
          uint32_t list[kChunk];
          for (uint32_t lo = r.begin(); lo < r.end(); lo += kChunk) {
            const uint32_t hi = std::min(r.end(), lo + kChunk);
            uint32_t count = 0, t = lo;
#if defined(__AVX512F__) && defined(__AVX512BW__)
            const __m512i step = _mm512_set1_epi32(16);
            __m512i idx = _mm512_add_epi32(
                _mm512_set1_epi32(static_cast<int>(lo)),
                _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
            for (; t + 16 <= hi; t += 16) {
              __mmask16 mask = 0;
              for (const FieldGradients::TouchedView& view : views) {
                const __m128i st =
                    _mm_loadu_si128(reinterpret_cast<const __m128i*>(view.stamp + t));
                mask |= _mm_cmpeq_epi8_mask(st, _mm_set1_epi8(static_cast<char>(view.epoch)));
              }
              _mm512_mask_compressstoreu_epi32(list + count, mask, idx);
              count += static_cast<uint32_t>(__builtin_popcount(mask));
              idx = _mm512_add_epi32(idx, step);
            }
#endif
            for (; t < hi; ++t) {
              bool any = false;
              for (const FieldGradients::TouchedView& view : views) any |= view.touched(t);
              list[count] = t;
              count += any;
            }
            for (uint32_t i = 0; i < count; ++i) {
              if (i + kPrefetchTexels < count) {
                const uint32_t next = list[i + kPrefetchTexels];
                const size_t o = size_t{next} * kChannels;
                for (const float* a : {p + o, m + o, v + o}) PrefetchTexel<1>(a);
                for (const FieldGradients::TouchedView& view : views) {
                  PrefetchTexel<0>(view.texel(next));
                }
              }
              update(list[i]);
            }
          }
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

void DenseAdamReference::Step(const FieldGradients& grads, NeuralGraspnessField* field) {
  std::array<Consts, kNumParamGroups> k{};
  const std::array<bool, kNumParamGroups> active = BeginStep(options_, state_, &k);
  for (int b = 0; b < kNumBranches; ++b) {
    if (active[PlaneGroup(b)]) {
      UpdatePlanesDense(field->planes(b).data(), state_.plane_m(b), state_.plane_v(b),
                        grads.plane_grad(b), k[PlaneGroup(b)]);
    }
    if (active[DecoderGroup(b)]) {
      UpdateDense(field->decoder(b).params(), state_.decoder_m(b), state_.decoder_v(b),
                  grads.decoder_grad(b), k[DecoderGroup(b)]);
    }
  }
  if (active[kDecodersGroup]) {
    Update(field->beta(), state_.beta_m(), state_.beta_v(), grads.beta_grad(), k[kDecodersGroup]);
  }
}

}  // namespace ngf::field
