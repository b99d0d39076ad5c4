#include "ngf/field/field.h"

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

// d ← d where the ReLU output h was positive, else 0.
inline void ReluMask(const float* __restrict h, float* __restrict d, int n) {
  for (int i = 0; i < n; ++i) d[i] = h[i] > 0.0f ? d[i] : 0.0f;
}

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
  // Per plane and sample: set-wide texel index of the (col0, row0) corner and the bilinear
  // fractions along the plane's width (fu) and height (fv).
  struct Corners {
    alignas(64) uint32_t base[kPlanesPerSet][kMaxTile];
    alignas(64) float fu[kPlanesPerSet][kMaxTile];
    alignas(64) float fv[kPlanesPerSet][kMaxTile];
  };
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

// ---------------------------------------------------------------------------------------------
// FieldGradients

struct FieldGradients::PlaneGrad {
  explicit PlaneGrad(uint32_t texels)
      : num_texels(texels),
        grad(static_cast<float*>(detail::AllocateZeroed(Bytes(texels)))),
        flags(new uint8_t[texels]()),
        list(new uint32_t[texels]) {}
  ~PlaneGrad() { detail::FreeZeroed(grad, Bytes(num_texels)); }
  static size_t Bytes(uint32_t texels) { return sizeof(float) * kC * texels; }
  PlaneGrad(const PlaneGrad&) = delete;
  PlaneGrad& operator=(const PlaneGrad&) = delete;

  float* Touch(uint32_t t) {
    if (!flags[t]) {
      flags[t] = 1;
      list[count++] = t;
    }
    return grad + static_cast<size_t>(t) * kC;
  }

  uint32_t num_texels;
  float* grad;  // zeroed, 64-byte aligned, huge pages when large
  std::unique_ptr<uint8_t[]> flags;
  std::unique_ptr<uint32_t[]> list;
  uint32_t count = 0;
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
    if (PlaneGrad* p = planes_[b].get()) {
      for (uint32_t i = 0; i < p->count; ++i) {
        const uint32_t t = p->list[i];
        std::memset(p->grad + static_cast<size_t>(t) * kC, 0, kC * sizeof(float));
        p->flags[t] = 0;
      }
      p->count = 0;
    }
    std::fill(decoder_[b].begin(), decoder_[b].end(), 0.0f);
  }
  beta_grad_ = 0;
}

void FieldGradients::Add(const FieldGradients& other) {
  for (int b = 0; b < kNumBranches; ++b) {
    assert(num_texels_[b] == other.num_texels_[b]);
    if (const PlaneGrad* src = other.planes_[b].get(); src != nullptr && src->count > 0) {
      PlaneGrad& dst = EnsureAllocated(b);
      // Mark serially (cheap), add in parallel (each texel is independent, so the result does
      // not depend on the threads).
      for (uint32_t i = 0; i < src->count; ++i) dst.Touch(src->list[i]);
      auto add = [&](uint32_t begin, uint32_t end) {
        for (uint32_t i = begin; i < end; ++i) {
          const size_t off = static_cast<size_t>(src->list[i]) * kC;
          Eigen::Map<Vec32f>(dst.grad + off) += Eigen::Map<const Vec32f>(src->grad + off);
        }
      };
      constexpr uint32_t kGrain = 4096;
      if (src->count <= kGrain) {
        add(0, src->count);
      } else {
        tbb::parallel_for(tbb::blocked_range<uint32_t>(0, src->count, kGrain),
                          [&](const tbb::blocked_range<uint32_t>& r) { add(r.begin(), r.end()); });
      }
    }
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
  return p != nullptr && p->flags[texel] != 0;
}

absl::Span<const float> FieldGradients::plane_grad(int branch) const {
  const PlaneGrad* p = planes_[branch].get();
  if (p == nullptr) return {};
  return absl::Span<const float>(p->grad, static_cast<size_t>(p->num_texels) * kC);
}

float* FieldGradients::TouchTexel(int branch, uint32_t texel) {
  assert(texel < num_texels_[branch]);
  return EnsureAllocated(branch).Touch(texel);
}

void Reduce(absl::Span<FieldGradients* const> parts, FieldGradients* out) {
  for (FieldGradients* part : parts) {
    assert(part != out);
    out->Add(*part);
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

// Per-plane constants of the texel-coordinate map x = (p − min)·(N − 1)/(max − min), computed
// in double so the bilinear fractions are accurate to float rounding even on 210-texel planes.
struct PlaneMap {
  int axis_u, axis_v;
  double lo_u, lo_v, scale_u, scale_v, max_u, max_v;
  int width;
  uint32_t offset;
};

std::array<PlaneMap, kPlanesPerSet> PlaneMaps(const FeaturePlanes& planes) {
  std::array<PlaneMap, kPlanesPerSet> maps;
  const Bounds3f& b = planes.bounds_W();
  for (int p = 0; p < kPlanesPerSet; ++p) {
    const int axes = p % kPlanesPerLevel;
    const PlaneShape s = planes.shape(p);
    PlaneMap& m = maps[p];
    m.axis_u = PlaneAxisU(axes);
    m.axis_v = PlaneAxisV(axes);
    m.lo_u = b.min[m.axis_u];
    m.lo_v = b.min[m.axis_v];
    m.scale_u = (s.width - 1) / (static_cast<double>(b.max[m.axis_u]) - b.min[m.axis_u]);
    m.scale_v = (s.height - 1) / (static_cast<double>(b.max[m.axis_v]) - b.min[m.axis_v]);
    m.max_u = s.width - 1;
    m.max_v = s.height - 1;
    m.width = s.width;
    m.offset = planes.plane_offset(p);
  }
  return maps;
}

// Per plane: clamps the continuous texel coordinates to [0, N − 1] (NaN reads 0) and splits
// them into the lower corner (at most N − 2, so the upper corner exists; at the far border the
// fraction is 1) and the fraction. Branch-free loops over contiguous arrays, so they vectorise.
void ComputeCorners(const FeaturePlanes& planes, const double (&coord)[3][kMaxTile], int n,
                    FieldWorkspace::Impl::Corners& c) {
  const std::array<PlaneMap, kPlanesPerSet> maps = PlaneMaps(planes);
  for (int p = 0; p < kPlanesPerSet; ++p) {
    const PlaneMap& m = maps[p];
    const double* __restrict pu = coord[m.axis_u];
    const double* __restrict pv = coord[m.axis_v];
    float* __restrict fu = c.fu[p];
    float* __restrict fv = c.fv[p];
    uint32_t* __restrict base = c.base[p];
    const int last_u = m.width - 2, last_v = static_cast<int>(m.max_v) - 1;
    for (int j = 0; j < n; ++j) {
      double u = (pu[j] - m.lo_u) * m.scale_u;
      double v = (pv[j] - m.lo_v) * m.scale_v;
      u = u > 0 ? u : 0;
      v = v > 0 ? v : 0;
      u = u < m.max_u ? u : m.max_u;
      v = v < m.max_v ? v : m.max_v;
      int iu = static_cast<int>(u), iv = static_cast<int>(v);
      iu = iu < last_u ? iu : last_u;
      iv = iv < last_v ? iv : last_v;
      fu[j] = static_cast<float>(u - iu);
      fv[j] = static_cast<float>(v - iv);
      base[j] = m.offset + static_cast<uint32_t>(iv * m.width + iu);
    }
  }
}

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
      Vec32f acc = Vec32f::Zero();
      for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
        const int p = PlaneIndex(level, axes);
        const float fu = tile.fu[p][j], fv = tile.fv[p][j];
        const float* t00 = data + static_cast<size_t>(tile.base[p][j]) * kC;
        const float* t01 = t00 + stride[p];
        acc += ((1 - fu) * (1 - fv)) * Eigen::Map<const Vec32f>(t00);
        acc += (fu * (1 - fv)) * Eigen::Map<const Vec32f>(t00 + kC);
        acc += ((1 - fu) * fv) * Eigen::Map<const Vec32f>(t01);
        acc += (fu * fv) * Eigen::Map<const Vec32f>(t01 + kC);
      }
      Eigen::Map<Vec32f>(features + j * kF + level * kC) = acc;
    }
  }
}

// The three 16 × 64 products of the first decoder layer, register-blocked by hand (no packing,
// bias and ReLU fused). Activations are column-major: f is kF × n, h1 and d_h1 are kH × n; the
// weight W1 is column-major kH × kF (column c at w1 + c·kH).
using V16 = Eigen::Matrix<float, kH, 1>;
using CV16 = Eigen::Map<const V16>;

// h1 = relu(W1·f + b1).
void Layer1Forward(const float* w1, const float* b1, const float* f, float* h1, int n) {
  constexpr int kB = 8;  // samples per block: 8 independent accumulators
  const V16 bias = CV16(b1);
  int j = 0;
  for (; j + kB <= n; j += kB) {
    V16 a[kB];
    for (int s = 0; s < kB; ++s) a[s] = bias;
    const float* fj = f + j * kF;
    for (int c = 0; c < kF; ++c) {
      const V16 wc = CV16(w1 + c * kH);
      for (int s = 0; s < kB; ++s) a[s] += wc * fj[s * kF + c];
    }
    for (int s = 0; s < kB; ++s) Eigen::Map<V16>(h1 + (j + s) * kH) = a[s].cwiseMax(0.0f);
  }
  for (; j < n; ++j) {
    V16 a = bias;
    for (int c = 0; c < kF; ++c) a += CV16(w1 + c * kH) * f[j * kF + c];
    Eigen::Map<V16>(h1 + j * kH) = a.cwiseMax(0.0f);
  }
}

// dW1 += d_h1·fᵀ, 16 columns of dW1 at a time in registers.
void Layer1WeightGrad(const float* d_h1, const float* f, float* dw1, int n) {
  constexpr int kQ = 16;
  for (int cb = 0; cb < kF; cb += kQ) {
    V16 a[kQ];
    for (int q = 0; q < kQ; ++q) a[q] = CV16(dw1 + (cb + q) * kH);
    for (int j = 0; j < n; ++j) {
      const V16 d = CV16(d_h1 + j * kH);
      const float* fj = f + j * kF + cb;
      for (int q = 0; q < kQ; ++q) a[q] += d * fj[q];
    }
    for (int q = 0; q < kQ; ++q) Eigen::Map<V16>(dw1 + (cb + q) * kH) = a[q];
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

// The decoder on one tile, templated on the output size K and the tile width N (kMaxTile, or
// Eigen::Dynamic for partial tiles), so full tiles run on compile-time sizes. Activations are
// column-major (features × samples) in 64-byte aligned workspace buffers.
template <int K, int N>
struct MlpKernel {
  using MatH = Eigen::Matrix<float, kH, N>;
  using MatO = Eigen::Matrix<float, K, N>;
  template <typename M>
  using CMap = Eigen::Map<const M, Eigen::Aligned64>;
  template <typename M>
  using MMap = Eigen::Map<M, Eigen::Aligned64>;
  template <typename M>
  using WMap = Eigen::Map<const M>;  // parameters: no alignment guarantee
  template <typename M>
  using GMap = Eigen::Map<M>;

  static void Forward(const float* w, int n, const float* f_p, float* h1_p, float* h2_p,
                      float* o_p) {
    WMap<Eigen::Matrix<float, kH, kH>> w2(w + Mlp::kW2Offset);
    WMap<Eigen::Matrix<float, kH, 1>> b2(w + Mlp::kB2Offset);
    WMap<Eigen::Matrix<float, K, kH>> w3(w + Mlp::kW3Offset);
    WMap<Eigen::Matrix<float, K, 1>> b3(w + Mlp::kW3Offset + K * kH);
    CMap<MatH> h1(h1_p, kH, n);
    MMap<MatH> h2(h2_p, kH, n);
    Layer1Forward(w + Mlp::kW1Offset, w + Mlp::kB1Offset, f_p, h1_p, n);
    const Eigen::Matrix<float, kH, kH> w2c = w2;
    h2.noalias() = w2c.lazyProduct(h1);
    h2 = (h2.colwise() + b2).cwiseMax(0.0f);
    // Layer 3: K dot products per sample (K = 1 or 3, too few rows for a vectorised product).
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
    WMap<Eigen::Matrix<float, kH, kH>> w2(w + Mlp::kW2Offset);
    WMap<Eigen::Matrix<float, K, kH>> w3(w + Mlp::kW3Offset);
    GMap<Eigen::Matrix<float, kH, 1>> db1(dw + Mlp::kB1Offset);
    GMap<Eigen::Matrix<float, kH, kH>> dw2(dw + Mlp::kW2Offset);
    GMap<Eigen::Matrix<float, kH, 1>> db2(dw + Mlp::kB2Offset);
    GMap<Eigen::Matrix<float, K, kH>> dw3(dw + Mlp::kW3Offset);
    GMap<Eigen::Matrix<float, K, 1>> db3(dw + Mlp::kW3Offset + K * kH);
    CMap<MatH> h1(h1_p, kH, n);
    CMap<MatO> d_o(d_o_p, K, n);
    MMap<MatH> d_h2(d_h2_p, kH, n), d_h1(d_h1_p, kH, n);

    // Layer 3: dW3 rows and d_h2 as K vector updates per sample.
    V16 w3r[K], dw3r[K];
    for (int r = 0; r < K; ++r) {
      w3r[r] = w3.row(r).transpose();
      dw3r[r] = dw3.row(r).transpose();
    }
    for (int j = 0; j < n; ++j) {
      const V16 hj = CV16(h2_p + j * kH);
      V16 dh = V16::Zero();
      for (int r = 0; r < K; ++r) {
        const float g = d_o_p[j * K + r];
        dw3r[r] += hj * g;
        dh += w3r[r] * g;
      }
      Eigen::Map<V16>(d_h2_p + j * kH) = dh;
    }
    for (int r = 0; r < K; ++r) dw3.row(r) = dw3r[r].transpose();
    db3 += d_o.rowwise().sum();
    ReluMask(h2_p, d_h2_p, kH * n);
    dw2.noalias() += d_h2.lazyProduct(h1.transpose());
    db2 += d_h2.rowwise().sum();
    const Eigen::Matrix<float, kH, kH> w2t = w2.transpose();
    d_h1.noalias() = w2t.lazyProduct(d_h2);
    ReluMask(h1_p, d_h1_p, kH * n);
    Layer1WeightGrad(d_h1_p, f_p, dw + Mlp::kW1Offset, n);
    db1 += d_h1.rowwise().sum();
    Layer1InputGrad(w + Mlp::kW1Offset, d_h1_p, d_f_p, n);
  }
};

// Calls fn(MlpKernel<K, N>{}) for out_dim k and tile width n.
template <typename Fn>
void RunMlp(int k, int n, Fn&& fn) {
  if (k == 1) {
    if (n == kMaxTile) {
      fn(MlpKernel<1, kMaxTile>{});
    } else {
      fn(MlpKernel<1, Eigen::Dynamic>{});
    }
  } else {
    assert(k == 3);
    if (n == kMaxTile) {
      fn(MlpKernel<3, kMaxTile>{});
    } else {
      fn(MlpKernel<3, Eigen::Dynamic>{});
    }
  }
}

// Adds dL/d(features) into the corner texels of `grad` (dense, texel-major); mark(t) records
// texel t as touched.
template <typename MarkFn>
void Scatter(const FeaturePlanes& planes, int n, const FieldWorkspace::Impl::Corners& tile,
             const float* d_features, float* grad, MarkFn&& mark) {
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
      const Vec32f d = Eigen::Map<const Vec32f>(d_features + j * kF + level * kC);
      for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
        const int p = PlaneIndex(level, axes);
        const float fu = tile.fu[p][j], fv = tile.fv[p][j];
        const uint32_t t00 = tile.base[p][j], t01 = t00 + width[p];
        float* g00 = grad + static_cast<size_t>(t00) * kC;
        float* g01 = g00 + stride[p];
        Eigen::Map<Vec32f>(g00) += ((1 - fu) * (1 - fv)) * d;
        Eigen::Map<Vec32f>(g00 + kC) += (fu * (1 - fv)) * d;
        Eigen::Map<Vec32f>(g01) += ((1 - fu) * fv) * d;
        Eigen::Map<Vec32f>(g01 + kC) += (fu * fv) * d;
        mark(t00);
        mark(t00 + 1);
        mark(t01);
        mark(t01 + 1);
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
    if (src == b) ComputeCorners(planes_[b], ws.coord, n, ws.corners[b]);
    Gather(planes_[b], n, ws.corners[src], tile.features);

    const int k = decoders_[b].out_dim();
    RunMlp(k, n, [&](auto kernel) {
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

    RunMlp(k, n, [&](auto kernel) {
      kernel.Backward(decoders_[b].params().data(), out->decoder_[b].data(), n, tile.features,
                      tile.h1, tile.h2, dy, ws.d_h2, ws.d_h1, ws.d_features);
    });

    FieldGradients::PlaneGrad& pg = out->EnsureAllocated(b);
    Scatter(planes_[b], n, ws.corners[ws.corner_src[b]], ws.d_features, pg.grad,
            [&pg](uint32_t t) { pg.Touch(t); });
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
