#include "ngf/field/field.h"

#include <immintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <Eigen/Core>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>

#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "tile_kernels.h"

namespace ngf::field {

const char* BranchName(int branch) {
  switch (branch) {
    case kGeometryBranch:
      return "geometry";
    case kAppearanceBranch:
      return "appearance";
    case kGraspnessBranch:
      return "graspness";
  }
  return "unknown";
}

namespace {

constexpr int kH = Mlp::kHidden;
constexpr int kF = kFeatureDim;
constexpr int kC = kChannels;

using Vec32f = Eigen::Matrix<float, kC, 1>;
using internal::ComputeCorners;
using internal::CV16;
using internal::DenseLayer;
using internal::V16;

// Prefetch distance (samples) of the plane gathers and gradient scatters.
constexpr int kPrefetchAhead = 4;

// Prefetches the 2×2 corner texels of the plane at `t00` (row stride `stride` floats) for
// reading (kWrite = 0) or writing (1): two rows of two 128-byte texels = 4 lines each.
template <int kWrite>
inline void PrefetchCorners(const float* t00, int stride) {
  for (int line = 0; line < 4; ++line) {
    __builtin_prefetch(t00 + 16 * line, kWrite, 3);
    __builtin_prefetch(t00 + stride + 16 * line, kWrite, 3);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FieldWorkspace

struct FieldWorkspace::Impl {
  using Corners = internal::TileCorners;
  struct BranchTile {
    alignas(64) float features[kF * kMaxTile];  // column-major 64 × n
    alignas(64) float h1[kH * kMaxTile];        // post-ReLU
    alignas(64) float h2[kH * kMaxTile];
    alignas(64) float out[Mlp::kMaxOut * kMaxTile];  // post-activation, k × n
  };
  int n = 0;
  HeadMask heads = 0;
  // The points as double, structure of arrays.
  alignas(64) double coord[3][kMaxTile];
  // corners[corner_src[b]] holds branch b's corners (branches with equal grids share them).
  Corners corners[kNumBranches];
  int corner_src[kNumBranches] = {0, 1, 2};
  BranchTile branch[kNumBranches];
  // Backward scratch, shared by the branches.
  alignas(64) float d_out[Mlp::kMaxOut * kMaxTile];
  alignas(64) float d_h2[kH * kMaxTile];
  alignas(64) float d_h1[kH * kMaxTile];
  alignas(64) float d_features[kF * kMaxTile];
};

FieldWorkspace::FieldWorkspace() : impl_(std::make_unique<Impl>()) {}
FieldWorkspace::~FieldWorkspace() = default;
FieldWorkspace::FieldWorkspace(FieldWorkspace&&) noexcept = default;
FieldWorkspace& FieldWorkspace::operator=(FieldWorkspace&&) noexcept = default;
int FieldWorkspace::size() const { return impl_->n; }
HeadMask FieldWorkspace::heads() const { return impl_->heads; }

void FieldWorkspace::Compact(absl::Span<const int> keep) {
  Impl& ws = *impl_;
  const int m = static_cast<int>(keep.size());
  assert(m <= ws.n);
  // keep[j] ≥ j, so moving forwards never overwrites a sample still to move.
  for (int j = 0; j < m; ++j) {
    const int i = keep[j];
    assert(i >= j && i < ws.n && (j == 0 || i > keep[j - 1]));
    if (i == j) continue;
    for (int a = 0; a < 3; ++a) ws.coord[a][j] = ws.coord[a][i];
    for (int b = 0; b < kNumBranches; ++b) {
      if (!(ws.heads & (1u << b))) continue;
      if (ws.corner_src[b] == b) {
        Impl::Corners& c = ws.corners[b];
        for (int p = 0; p < kPlanesPerSet; ++p) {
          c.base[p][j] = c.base[p][i];
          for (int k = 0; k < 4; ++k) c.w[k][p][j] = c.w[k][p][i];
        }
      }
      Impl::BranchTile& t = ws.branch[b];
      const int k = HeadDim(b);
      std::memcpy(t.features + j * kF, t.features + i * kF, sizeof(float) * kF);
      std::memcpy(t.h1 + j * kH, t.h1 + i * kH, sizeof(float) * kH);
      std::memcpy(t.h2 + j * kH, t.h2 + i * kH, sizeof(float) * kH);
      std::memcpy(t.out + j * k, t.out + i * k, sizeof(float) * k);
    }
  }
  ws.n = m;
}

FieldWorkspace& ThreadLocalWorkspace() {
  thread_local FieldWorkspace ws;
  return ws;
}

// ---------------------------------------------------------------------------------------------
// FieldGradients

// Touched-texel bookkeeping with per-texel epoch stamps: stamp[t] == epoch marks texel t touched
// since the last Clear; stamp 0 means its accumulators are zero; any other stamp means they hold
// stale values from an earlier epoch, zeroed on the next touch. So Clear is O(1) (a new epoch)
// and zeroing happens while the texel is being written anyway. When the 8-bit epoch wraps (every
// 255 clears) stale texels are zeroed in one dense pass.
struct FieldGradients::PlaneGrad {
  explicit PlaneGrad(uint32_t texels)
      : num_texels(texels),
        grad(static_cast<float*>(detail::AllocateZeroed(Bytes(texels)))),
        stamp(new uint8_t[texels]()),
        list(new uint32_t[texels + 1]) {}
  ~PlaneGrad() { detail::FreeZeroed(grad, Bytes(num_texels)); }
  static size_t Bytes(uint32_t texels) { return sizeof(float) * kC * texels; }
  PlaneGrad(const PlaneGrad&) = delete;
  PlaneGrad& operator=(const PlaneGrad&) = delete;

  float* texel(uint32_t t) { return grad + static_cast<size_t>(t) * kC; }
  bool touched(uint32_t t) const { return stamp[t] == epoch; }

  // Marks t touched; its accumulators are zero the first time in an epoch.
  float* Touch(uint32_t t) {
    if (stamp[t] != epoch) {
      if (stamp[t] != 0) std::memset(texel(t), 0, kC * sizeof(float));
      stamp[t] = epoch;
      list[count++] = t;
    }
    return texel(t);
  }
  // Marks t touched; true if it already was (its accumulators hold this epoch's sum), false if
  // its values are undefined (the caller overwrites them).
  bool TouchNoZero(uint32_t t) {
    if (stamp[t] == epoch) return true;
    stamp[t] = epoch;
    list[count++] = t;
    return false;
  }

  // The touched texels in increasing order into out[0, count) (out holds num_texels + 1).
  void SortedTouched(uint32_t* out) const {
    uint32_t k = 0, t = 0;
#if defined(__AVX512F__) && defined(__AVX512BW__)
    const __m512i step = _mm512_set1_epi32(16);
    const __m128i e = _mm_set1_epi8(static_cast<char>(epoch));
    __m512i idx = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    for (; t + 16 <= num_texels; t += 16) {
      const __m128i st = _mm_loadu_si128(reinterpret_cast<const __m128i*>(stamp.get() + t));
      const __mmask16 m = _mm_cmpeq_epi8_mask(st, e);
      _mm512_mask_compressstoreu_epi32(out + k, m, idx);
      k += static_cast<uint32_t>(__builtin_popcount(m));
      idx = _mm512_add_epi32(idx, step);
    }
#endif
    for (; t < num_texels; ++t) {
      out[k] = t;
      k += stamp[t] == epoch;
    }
    assert(k == count);
  }

  void Clear() {
    count = 0;
    if (++epoch == 0) {
      ZeroStale(0);
      epoch = 1;
    }
  }
  // Zeroes every texel whose stamp is neither 0 nor `keep` and restamps it 0.
  void ZeroStale(uint8_t keep) {
    for (uint32_t t = 0; t < num_texels; ++t) {
      if (stamp[t] != 0 && stamp[t] != keep) {
        std::memset(texel(t), 0, kC * sizeof(float));
        stamp[t] = 0;
      }
    }
  }

  uint32_t num_texels;
  float* grad;  // 64-byte aligned, huge pages when large; see the stamps for which are valid
  std::unique_ptr<uint8_t[]> stamp;
  std::unique_ptr<uint32_t[]> list;
  std::vector<uint8_t> fresh;    // scratch of AddPlanes, per texel
  std::vector<uint32_t> sorted;  // scratch of AddPlanes, num_texels + 1
  uint32_t count = 0;
  uint8_t epoch = 1;
};

FieldGradients::FieldGradients(const NeuralGraspnessField& field) {
  for (int b = 0; b < kNumBranches; ++b) {
    num_texels_[b] = field.planes(b).num_texels();
    decoder_[b].assign(field.decoder(b).num_params(), 0.0f);
  }
}
FieldGradients::~FieldGradients() = default;
FieldGradients::FieldGradients(FieldGradients&&) noexcept = default;
FieldGradients& FieldGradients::operator=(FieldGradients&&) noexcept = default;

FieldGradients::PlaneGrad& FieldGradients::EnsureAllocated(int branch) {
  if (!planes_[branch]) planes_[branch] = std::make_unique<PlaneGrad>(num_texels_[branch]);
  return *planes_[branch];
}

void FieldGradients::Clear() {
  for (int b = 0; b < kNumBranches; ++b) {
    if (PlaneGrad* p = planes_[b].get()) p->Clear();
    std::fill(decoder_[b].begin(), decoder_[b].end(), 0.0f);
  }
  beta_grad_ = 0;
}

void FieldGradients::AddPlanes(int b, FieldGradients& other, bool clear_other) {
  assert(num_texels_[b] == other.num_texels_[b]);
  PlaneGrad* src = other.planes_[b].get();
  if (src == nullptr || src->count == 0) return;
  if (clear_other && planes_[b] != nullptr && planes_[b]->count == 0) {
    // this is zero and other is to be cleared: take other's accumulators (exactly 0 + other's,
    // but for the sign of zeros) and hand it this one's empty set.
    std::swap(planes_[b], other.planes_[b]);
    return;
  }
  PlaneGrad& dst = EnsureAllocated(b);
  // Mark serially in other's first-touch order (cheap: one byte per texel; fresh[t] remembers
  // that dst held nothing for t yet), then add in texel order (the arrays are walked forwards)
  // and in parallel (each texel is independent, so the result does not depend on the threads).
  if (dst.fresh.empty()) dst.fresh.resize(dst.num_texels);
  if (dst.sorted.empty()) dst.sorted.resize(dst.num_texels + 1);
  uint8_t* fresh = dst.fresh.data();
  for (uint32_t i = 0; i < src->count; ++i) {
    const uint32_t t = src->list[i];
    fresh[t] = !dst.TouchNoZero(t);
  }
  const uint32_t* order = dst.sorted.data();
  src->SortedTouched(dst.sorted.data());
  auto add = [&](uint32_t begin, uint32_t end) {
    for (uint32_t i = begin; i < end; ++i) {
      const uint32_t t = order[i];
      Eigen::Map<Vec32f> d(dst.texel(t));
      const Eigen::Map<const Vec32f> g(src->texel(t));
      if (fresh[t]) {
        d = g + Vec32f::Zero();  // 0 + g, as when accumulating into zeroed storage
      } else {
        d += g;
      }
    }
  };
  constexpr uint32_t kGrain = 4096;
  if (src->count <= kGrain) {
    add(0, src->count);
  } else {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, src->count, kGrain),
                      [&](const tbb::blocked_range<uint32_t>& r) { add(r.begin(), r.end()); });
  }
  if (clear_other) src->Clear();
}

void FieldGradients::Add(const FieldGradients& other) {
  for (int b = 0; b < kNumBranches; ++b) {
    AddPlanes(b, const_cast<FieldGradients&>(other), /*clear_other=*/false);
    assert(decoder_[b].size() == other.decoder_[b].size());
    for (size_t i = 0; i < decoder_[b].size(); ++i) decoder_[b][i] += other.decoder_[b][i];
  }
  beta_grad_ += other.beta_grad_;
}

absl::Span<const uint32_t> FieldGradients::touched_texels(int branch) const {
  const PlaneGrad* p = planes_[branch].get();
  if (p == nullptr) return {};
  return absl::Span<const uint32_t>(p->list.get(), p->count);
}

bool FieldGradients::touched(int branch, uint32_t texel) const {
  const PlaneGrad* p = planes_[branch].get();
  return p != nullptr && p->touched(texel);
}

void FieldGradients::SortedTouchedTexels(int branch, std::vector<uint32_t>* out) const {
  const PlaneGrad* p = planes_[branch].get();
  if (p == nullptr) {
    out->clear();
    return;
  }
  out->resize(p->num_texels + 1);
  p->SortedTouched(out->data());
  out->resize(p->count);
}

FieldGradients::TouchedView FieldGradients::touched_view(int branch) const {
  const PlaneGrad* p = planes_[branch].get();
  if (p == nullptr) return {};
  return {p->stamp.get(), p->grad, p->epoch};
}

absl::Span<const float> FieldGradients::plane_grad(int branch) const {
  PlaneGrad* p = planes_[branch].get();
  if (p == nullptr) return {};
  p->ZeroStale(p->epoch);  // the dense view: untouched texels must read 0
  return absl::Span<const float>(p->grad, static_cast<size_t>(p->num_texels) * kC);
}

const float* FieldGradients::touched_plane_grad(int branch) const {
  const PlaneGrad* p = planes_[branch].get();
  return p == nullptr ? nullptr : p->grad;
}

float* FieldGradients::TouchTexel(int branch, uint32_t texel) {
  assert(texel < num_texels_[branch]);
  return EnsureAllocated(branch).Touch(texel);
}

void Reduce(absl::Span<FieldGradients* const> parts, FieldGradients* out) {
  for (FieldGradients* part : parts) {
    assert(part != out);
    for (int b = 0; b < kNumBranches; ++b) {
      out->AddPlanes(b, *part, /*clear_other=*/true);
      for (size_t i = 0; i < out->decoder_[b].size(); ++i) {
        out->decoder_[b][i] += part->decoder_[b][i];
      }
      std::fill(part->decoder_[b].begin(), part->decoder_[b].end(), 0.0f);
    }
    out->beta_grad_ += part->beta_grad_;
    part->beta_grad_ = 0;
  }
}

void ReduceReference(absl::Span<FieldGradients* const> parts, FieldGradients* out) {
  for (FieldGradients* part : parts) {
    assert(part != out);
    for (int b = 0; b < kNumBranches; ++b) {
      for (uint32_t t : part->touched_texels(b)) {
        Eigen::Map<Vec32f>(out->TouchTexel(b, t)) +=
            Eigen::Map<const Vec32f>(part->touched_plane_grad(b) + size_t{t} * kC);
      }
      for (size_t i = 0; i < out->decoder_grad(b).size(); ++i) {
        out->decoder_grad(b)[i] += part->decoder_grad(b)[i];
      }
    }
    out->beta_grad() += part->beta_grad();
    part->Clear();
  }
}

// ---------------------------------------------------------------------------------------------
// NeuralGraspnessField

absl::StatusOr<NeuralGraspnessField> NeuralGraspnessField::Create(const FieldConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  NeuralGraspnessField f;
  f.config_ = config;
  f.bounds_W_ = config.EnlargedBounds();
  for (int b = 0; b < kNumBranches; ++b) {
    const bool color = b == kAppearanceBranch;
    const float coarse = color ? config.color_coarse_res_m : config.coarse_res_m;
    const float fine = color ? config.color_fine_res_m : config.fine_res_m;
    f.planes_[b] = FeaturePlanes(f.bounds_W_, config.GridShape(coarse), config.GridShape(fine));
    Rng plane_rng(DeriveSeed(config.seed, static_cast<uint64_t>(b)));
    f.planes_[b].InitNormal(config.init_std, plane_rng);
    f.decoders_[b] = Mlp(HeadDim(b));
    Rng mlp_rng(DeriveSeed(config.seed, 100 + static_cast<uint64_t>(b)));
    f.decoders_[b].InitPyTorchDefault(mlp_rng);
  }
  f.beta_ = config.beta_init;
  return f;
}

size_t NeuralGraspnessField::num_params() const {
  size_t n = 1;  // β
  for (int b = 0; b < kNumBranches; ++b) n += planes_[b].num_values() + decoders_[b].num_params();
  return n;
}

namespace {

void Gather(const FeaturePlanes& planes, int n, const FieldWorkspace::Impl::Corners& tile,
            float* features) {
  const float* data = planes.data().data();
  int stride[kPlanesPerSet];
  for (int p = 0; p < kPlanesPerSet; ++p) stride[p] = planes.shape(p).width * kC;
  for (int j = 0; j < n; ++j) {
    if (j + kPrefetchAhead < n) {
      // The fine level; the coarse planes are small enough to stay cached.
      for (int p = PlaneIndex(1, 0); p < kPlanesPerSet; ++p) {
        PrefetchCorners<0>(data + static_cast<size_t>(tile.base[p][j + kPrefetchAhead]) * kC,
                           stride[p]);
      }
    }
    for (int level = 0; level < kLevels; ++level) {
      // Two short chains per plane (rows 0 and 1 of the corners) instead of one 12-term chain.
      Vec32f acc[2 * kPlanesPerLevel];
      for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
        const int p = PlaneIndex(level, axes);
        const float* t00 = data + static_cast<size_t>(tile.base[p][j]) * kC;
        const float* t01 = t00 + stride[p];
        acc[2 * axes] = tile.w[0][p][j] * Eigen::Map<const Vec32f>(t00) +
                        tile.w[1][p][j] * Eigen::Map<const Vec32f>(t00 + kC);
        acc[2 * axes + 1] = tile.w[2][p][j] * Eigen::Map<const Vec32f>(t01) +
                            tile.w[3][p][j] * Eigen::Map<const Vec32f>(t01 + kC);
      }
      Eigen::Map<Vec32f>(features + j * kF + level * kC) =
          (acc[0] + acc[1]) + (acc[2] + acc[3]) + (acc[4] + acc[5]);
    }
  }
}

// dW += d·xᵀ (dW kH × kIn, d kH × n, x kIn × n), 16 columns of dW at a time in registers; also
// db += Σ_j d_j when db is non-null.
template <int kIn>
void WeightGrad(const float* d, const float* x, float* dw, float* db, int n) {
  constexpr int kQ = 16;
  static_assert(kIn % kQ == 0);
  for (int cb = 0; cb < kIn; cb += kQ) {
    V16 a[kQ];
    for (int q = 0; q < kQ; ++q) a[q] = CV16(dw + (cb + q) * kH);
    for (int j = 0; j < n; ++j) {
      const V16 dj = CV16(d + j * kH);
      const float* xj = x + j * kIn + cb;
      for (int q = 0; q < kQ; ++q) a[q] += dj * xj[q];
    }
    for (int q = 0; q < kQ; ++q) Eigen::Map<V16>(dw + (cb + q) * kH) = a[q];
  }
  if (db != nullptr) {
    V16 a0 = V16::Zero(), a1 = V16::Zero();
    int j = 0;
    for (; j + 2 <= n; j += 2) {
      a0 += CV16(d + j * kH);
      a1 += CV16(d + (j + 1) * kH);
    }
    if (j < n) a0 += CV16(d + j * kH);
    Eigen::Map<V16>(db) += a0 + a1;
  }
}

// d_f = W1ᵀ·d_h1, two samples (8 accumulators of 16) at a time.
void Layer1InputGrad(const float* w1, const float* d_h1, float* d_f, int n) {
  alignas(64) float w1t[kF * kH];  // W1ᵀ column-major: column r (64 floats) = row r of W1
  for (int c = 0; c < kF; ++c) {
    for (int r = 0; r < kH; ++r) w1t[r * kF + c] = w1[c * kH + r];
  }
  constexpr int kParts = kF / kH;  // 4 vectors of 16 per 64-float column
  int j = 0;
  for (; j + 2 <= n; j += 2) {
    V16 a[2 * kParts];
    for (V16& v : a) v.setZero();
    for (int r = 0; r < kH; ++r) {
      const float d0 = d_h1[j * kH + r], d1 = d_h1[(j + 1) * kH + r];
      for (int q = 0; q < kParts; ++q) {
        const V16 wq = CV16(w1t + r * kF + q * kH);
        a[q] += wq * d0;
        a[kParts + q] += wq * d1;
      }
    }
    for (int q = 0; q < kParts; ++q) {
      Eigen::Map<V16>(d_f + j * kF + q * kH) = a[q];
      Eigen::Map<V16>(d_f + (j + 1) * kF + q * kH) = a[kParts + q];
    }
  }
  for (; j < n; ++j) {
    V16 a[kParts];
    for (V16& v : a) v.setZero();
    for (int r = 0; r < kH; ++r) {
      const float d = d_h1[j * kH + r];
      for (int q = 0; q < kParts; ++q) a[q] += CV16(w1t + r * kF + q * kH) * d;
    }
    for (int q = 0; q < kParts; ++q) Eigen::Map<V16>(d_f + j * kF + q * kH) = a[q];
  }
}

// The decoder on one tile of n samples, templated on the output size K. Activations are
// column-major (features × samples) in 64-byte aligned workspace buffers.
template <int K>
struct MlpKernel {
  static void Forward(const float* w, int n, const float* f_p, float* h1_p, float* h2_p,
                      float* o_p) {
    DenseLayer<kF, false>(w + Mlp::kW1Offset, w + Mlp::kB1Offset, f_p, nullptr, h1_p, n);
    DenseLayer<kH, false>(w + Mlp::kW2Offset, w + Mlp::kB2Offset, h1_p, nullptr, h2_p, n);
    // Layer 3: K dot products per sample (K = 1 or 3, too few rows for a vectorised product).
    Eigen::Map<const Eigen::Matrix<float, K, kH>> w3(w + Mlp::kW3Offset);
    const float* b3 = w + Mlp::kW3Offset + K * kH;
    V16 w3r[K];
    for (int r = 0; r < K; ++r) w3r[r] = w3.row(r).transpose();
    for (int j = 0; j < n; ++j) {
      const V16 hj = CV16(h2_p + j * kH);
      for (int r = 0; r < K; ++r) o_p[j * K + r] = b3[r] + w3r[r].dot(hj);
    }
  }

  static void Backward(const float* w, float* dw, int n, const float* f_p, const float* h1_p,
                       const float* h2_p, const float* d_o_p, float* d_h2_p, float* d_h1_p,
                       float* d_f_p) {
    Eigen::Map<const Eigen::Matrix<float, K, kH>> w3(w + Mlp::kW3Offset);
    Eigen::Map<Eigen::Matrix<float, K, kH>> dw3(dw + Mlp::kW3Offset);
    float* db3 = dw + Mlp::kW3Offset + K * kH;

    // Layer 3: dW3 rows, db3 and d_h2 (masked by the ReLU) as K vector updates per sample.
    V16 w3r[K], dw3r[K];
    float db3r[K];
    for (int r = 0; r < K; ++r) {
      w3r[r] = w3.row(r).transpose();
      dw3r[r] = dw3.row(r).transpose();
      db3r[r] = 0.0f;
    }
    for (int j = 0; j < n; ++j) {
      const V16 hj = CV16(h2_p + j * kH);
      V16 dh = V16::Zero();
      for (int r = 0; r < K; ++r) {
        const float g = d_o_p[j * K + r];
        dw3r[r] += hj * g;
        dh += w3r[r] * g;
        db3r[r] += g;
      }
      Eigen::Map<V16>(d_h2_p + j * kH) = (hj.array() > 0.0f).select(dh, 0.0f);
    }
    for (int r = 0; r < K; ++r) {
      dw3.row(r) = dw3r[r].transpose();
      db3[r] += db3r[r];
    }
    // Layer 2: dW2, db2, then d_h1 = W2ᵀ·d_h2 masked by h1's ReLU.
    WeightGrad<kH>(d_h2_p, h1_p, dw + Mlp::kW2Offset, dw + Mlp::kB2Offset, n);
    alignas(64) float w2t[kH * kH];
    Eigen::Map<Eigen::Matrix<float, kH, kH>> w2t_map(w2t);
    w2t_map = Eigen::Map<const Eigen::Matrix<float, kH, kH>>(w + Mlp::kW2Offset).transpose();
    DenseLayer<kH, true>(w2t, nullptr, d_h2_p, h1_p, d_h1_p, n);
    // Layer 1.
    WeightGrad<kF>(d_h1_p, f_p, dw + Mlp::kW1Offset, dw + Mlp::kB1Offset, n);
    Layer1InputGrad(w + Mlp::kW1Offset, d_h1_p, d_f_p, n);
  }
};

// Calls fn(MlpKernel<K>{}) for out_dim k.
template <typename Fn>
void RunMlp(int k, Fn&& fn) {
  if (k == 1) {
    fn(MlpKernel<1>{});
  } else {
    assert(k == 3);
    fn(MlpKernel<3>{});
  }
}

// acc[0..kC) ← (keep ? acc : 0) + w·d, branch-free (a stale texel's first touch in an epoch
// reads zeros instead of its old values).
inline void AccumulateTexel(float* __restrict acc, bool keep, float w, const float* __restrict d) {
#if defined(__AVX512F__)
  static_assert(kC == 32);
  const __mmask16 m = static_cast<__mmask16>(-static_cast<int>(keep));
  const __m512 ws = _mm512_set1_ps(w);
  const __m512 a0 = _mm512_maskz_load_ps(m, acc), a1 = _mm512_maskz_load_ps(m, acc + 16);
  _mm512_store_ps(acc, _mm512_fmadd_ps(ws, _mm512_load_ps(d), a0));
  _mm512_store_ps(acc + 16, _mm512_fmadd_ps(ws, _mm512_load_ps(d + 16), a1));
#else
  if (!keep) std::memset(acc, 0, kC * sizeof(float));
  Eigen::Map<Vec32f>(acc) += w * Eigen::Map<const Vec32f>(d);
#endif
}

// Adds dL/d(features) into the corner texels of `grad` (dense, texel-major, 64-byte aligned);
// touch(t) records texel t as touched and returns whether its accumulators already hold this
// epoch's values (else they are overwritten).
template <typename TouchFn>
void Scatter(const FeaturePlanes& planes, int n, const FieldWorkspace::Impl::Corners& tile,
             const float* d_features, float* grad, TouchFn&& touch) {
  uint32_t width[kPlanesPerSet];
  int stride[kPlanesPerSet];
  for (int p = 0; p < kPlanesPerSet; ++p) {
    width[p] = static_cast<uint32_t>(planes.shape(p).width);
    stride[p] = planes.shape(p).width * kC;
  }
  for (int j = 0; j < n; ++j) {
    if (j + kPrefetchAhead < n) {
      for (int p = PlaneIndex(1, 0); p < kPlanesPerSet; ++p) {
        PrefetchCorners<1>(grad + static_cast<size_t>(tile.base[p][j + kPrefetchAhead]) * kC,
                           stride[p]);
      }
    }
    for (int level = 0; level < kLevels; ++level) {
      const float* d = d_features + j * kF + level * kC;
      for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
        const int p = PlaneIndex(level, axes);
        const uint32_t t00 = tile.base[p][j], t01 = t00 + width[p];
        float* g00 = grad + static_cast<size_t>(t00) * kC;
        float* g01 = g00 + stride[p];
        AccumulateTexel(g00, touch(t00), tile.w[0][p][j], d);
        AccumulateTexel(g00 + kC, touch(t00 + 1), tile.w[1][p][j], d);
        AccumulateTexel(g01, touch(t01), tile.w[2][p][j], d);
        AccumulateTexel(g01 + kC, touch(t01 + 1), tile.w[3][p][j], d);
      }
    }
  }
}

}  // namespace

void NeuralGraspnessField::Forward(absl::Span<const Vec3f> points_W, HeadMask heads,
                                   FieldWorkspace& workspace, FieldOutputs out) const {
  FieldWorkspace::Impl& ws = workspace.impl();
  const int n = static_cast<int>(points_W.size());
  assert(n <= kMaxTile);
  ws.n = n;
  ws.heads = heads & kAllHeads;
  if (n == 0) return;
  for (int j = 0; j < n; ++j) {
    for (int a = 0; a < 3; ++a) ws.coord[a][j] = points_W[j][a];
  }
  for (int b = 0; b < kNumBranches; ++b) {
    if (!(ws.heads & (1u << b))) continue;
    FieldWorkspace::Impl::BranchTile& tile = ws.branch[b];
    int src = b;
    for (int e = 0; e < b; ++e) {
      if ((ws.heads & (1u << e)) && planes_[e].grid(0) == planes_[b].grid(0) &&
          planes_[e].grid(1) == planes_[b].grid(1)) {
        src = e;
        break;
      }
    }
    ws.corner_src[b] = src;
    if (src == b) ComputeCorners(internal::PlaneMaps(planes_[b]), ws.coord, n, ws.corners[b]);
    Gather(planes_[b], n, ws.corners[src], tile.features);

    const int k = decoders_[b].out_dim();
    RunMlp(k, [&](auto kernel) {
      kernel.Forward(decoders_[b].params().data(), n, tile.features, tile.h1, tile.h2, tile.out);
    });
    float* y = tile.out;
    absl::Span<float> dst;
    switch (b) {
      case kGeometryBranch: {
        Eigen::Map<Eigen::ArrayXf> a(y, n);
        a = a.tanh();  // Eigen's vectorised tanh (a few ulp)
        dst = out.sdf;
        break;
      }
      case kAppearanceBranch: {
        Eigen::Map<Eigen::ArrayXf> a(y, 3 * n);
        a = a.logistic();  // vectorised 1 / (1 + exp(−x))
        dst = out.rgb;
        break;
      }
      default:
        dst = out.grasp;
        break;
    }
    if (!dst.empty()) {
      assert(dst.size() >= static_cast<size_t>(k * n));
      std::memcpy(dst.data(), y, sizeof(float) * k * n);
    }
  }
}

void NeuralGraspnessField::Backward(FieldWorkspace& workspace, FieldOutputGrads grads,
                                    FieldGradients* out) const {
  FieldWorkspace::Impl& ws = workspace.impl();
  const int n = ws.n;
  if (n == 0) return;
  for (int b = 0; b < kNumBranches; ++b) {
    if (!(ws.heads & (1u << b))) continue;
    const absl::Span<const float> g =
        b == kGeometryBranch ? grads.sdf : (b == kAppearanceBranch ? grads.rgb : grads.grasp);
    if (g.empty()) continue;
    const int k = decoders_[b].out_dim();
    assert(g.size() >= static_cast<size_t>(k * n));
    const FieldWorkspace::Impl::BranchTile& tile = ws.branch[b];

    // dL/d(pre-activation).
    const float* y = tile.out;
    float* dy = ws.d_out;
    switch (b) {
      case kGeometryBranch:
        for (int j = 0; j < n; ++j) dy[j] = g[j] * (1.0f - y[j] * y[j]);
        break;
      case kAppearanceBranch:
        for (int j = 0; j < 3 * n; ++j) dy[j] = g[j] * (y[j] * (1.0f - y[j]));
        break;
      default:
        for (int j = 0; j < n; ++j) dy[j] = g[j];
        break;
    }

    RunMlp(k, [&](auto kernel) {
      kernel.Backward(decoders_[b].params().data(), out->decoder_[b].data(), n, tile.features,
                      tile.h1, tile.h2, dy, ws.d_h2, ws.d_h1, ws.d_features);
    });

    FieldGradients::PlaneGrad& pg = out->EnsureAllocated(b);
    // TouchNoZero, branch-free (the list has a spare slot for the unconditional write), with the
    // bookkeeping in locals (so the accumulator stores cannot alias it).
    uint8_t* __restrict stamp = pg.stamp.get();
    uint32_t* __restrict list = pg.list.get();
    uint32_t count = pg.count;
    const uint8_t epoch = pg.epoch;
    Scatter(planes_[b], n, ws.corners[ws.corner_src[b]], ws.d_features, pg.grad, [&](uint32_t t) {
      const bool was = stamp[t] == epoch;
      stamp[t] = epoch;
      list[count] = t;
      count += !was;
      return was;
    });
    pg.count = count;
  }
}

// ---------------------------------------------------------------------------------------------
// Batches

struct BatchContext::Impl {
  int slots = 1;
  std::vector<FieldWorkspace> workspaces;
  std::vector<FieldGradients> grads;  // slot 0 accumulates straight into the caller's object
};

BatchContext::BatchContext(const NeuralGraspnessField& field, int num_slots)
    : impl_(std::make_unique<Impl>()) {
  impl_->slots = num_slots > 0 ? num_slots : std::max(1, tbb::this_task_arena::max_concurrency());
  impl_->workspaces.resize(impl_->slots);
  for (int s = 1; s < impl_->slots; ++s) impl_->grads.emplace_back(field);
}
BatchContext::~BatchContext() = default;
int BatchContext::num_slots() const { return impl_->slots; }

namespace {

absl::Status CheckSizes(size_t n, HeadMask heads, size_t sdf, size_t rgb, size_t grasp,
                        const char* what) {
  const struct {
    HeadMask head;
    size_t size, want;
    const char* name;
  } checks[3] = {
      {kGeometry, sdf, n, "sdf"}, {kColor, rgb, 3 * n, "rgb"}, {kGraspness, grasp, n, "grasp"}};
  for (const auto& c : checks) {
    if ((heads & c.head) && c.size != 0 && c.size != c.want) {
      return InvalidArgument(what, ": ", c.name, " span has ", c.size, " floats for ", n,
                             " points (want ", c.want, " or 0)");
    }
  }
  return absl::OkStatus();
}

// Runs fn(slot, first_tile, end_tile) for every slot, contiguous runs of tiles per slot.
template <typename Fn>
void ForEachSlot(int slots, int tiles, Fn&& fn) {
  auto run = [&](int s) {
    const int t0 = static_cast<int>(static_cast<int64_t>(tiles) * s / slots);
    const int t1 = static_cast<int>(static_cast<int64_t>(tiles) * (s + 1) / slots);
    if (t1 > t0) fn(s, t0, t1);
  };
  if (slots == 1 || tiles <= 1) {
    for (int s = 0; s < slots; ++s) run(s);
    return;
  }
  tbb::parallel_for(
      tbb::blocked_range<int>(0, slots, 1),
      [&](const tbb::blocked_range<int>& r) {
        for (int s = r.begin(); s < r.end(); ++s) run(s);
      },
      tbb::simple_partitioner());
}

template <typename T>
absl::Span<T> Slice(absl::Span<T> s, size_t begin, size_t count) {
  return s.empty() ? s : s.subspan(begin, count);
}

}  // namespace

absl::Status ForwardBatch(const NeuralGraspnessField& field, absl::Span<const Vec3f> points_W,
                          HeadMask heads, FieldOutputs out, BatchContext* ctx) {
  const size_t n = points_W.size();
  NGF_RETURN_IF_ERROR(
      CheckSizes(n, heads, out.sdf.size(), out.rgb.size(), out.grasp.size(), "ForwardBatch"));
  BatchContext::Impl& c = ctx->impl();
  const int tiles = static_cast<int>((n + kMaxTile - 1) / kMaxTile);
  ForEachSlot(c.slots, tiles, [&](int s, int t0, int t1) {
    FieldWorkspace& ws = c.workspaces[s];
    for (int t = t0; t < t1; ++t) {
      const size_t begin = static_cast<size_t>(t) * kMaxTile;
      const size_t m = std::min<size_t>(kMaxTile, n - begin);
      field.Forward(
          points_W.subspan(begin, m), heads, ws,
          {Slice(out.sdf, begin, m), Slice(out.rgb, 3 * begin, 3 * m), Slice(out.grasp, begin, m)});
    }
  });
  return absl::OkStatus();
}

absl::Status BackwardBatch(const NeuralGraspnessField& field, absl::Span<const Vec3f> points_W,
                           HeadMask heads, FieldOutputGrads grads, BatchContext* ctx,
                           FieldGradients* out) {
  const size_t n = points_W.size();
  NGF_RETURN_IF_ERROR(CheckSizes(n, heads, grads.sdf.size(), grads.rgb.size(), grads.grasp.size(),
                                 "BackwardBatch"));
  BatchContext::Impl& c = ctx->impl();
  const int tiles = static_cast<int>((n + kMaxTile - 1) / kMaxTile);
  ForEachSlot(c.slots, tiles, [&](int s, int t0, int t1) {
    FieldWorkspace& ws = c.workspaces[s];
    FieldGradients* acc = s == 0 ? out : &c.grads[s - 1];
    for (int t = t0; t < t1; ++t) {
      const size_t begin = static_cast<size_t>(t) * kMaxTile;
      const size_t m = std::min<size_t>(kMaxTile, n - begin);
      field.Forward(points_W.subspan(begin, m), heads, ws, {});
      field.Backward(ws,
                     {Slice(grads.sdf, begin, m), Slice(grads.rgb, 3 * begin, 3 * m),
                      Slice(grads.grasp, begin, m)},
                     acc);
    }
  });
  std::vector<FieldGradients*> parts;
  for (FieldGradients& g : c.grads) parts.push_back(&g);
  Reduce(absl::MakeSpan(parts), out);
  return absl::OkStatus();
}

}  // namespace ngf::field
