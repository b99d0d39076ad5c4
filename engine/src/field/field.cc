#include "ngf/field/field.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <Eigen/Core>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>

#include "field/kernel_args.h"
#include "field/kernels/field_kernels.h"
#include "ngf/core/cpu.h"
#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/field/seeded_planes.h"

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

  // The touched texels in increasing order into out[0, count) (out holds
  // num_texels + internal::kScanSlack).
  void SortedTouched(uint32_t* out) const {
    [[maybe_unused]] const uint32_t k =
        internal::ActiveGradientKernels().sorted_touched(stamp.get(), num_texels, epoch, out);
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
  std::vector<uint32_t> sorted;  // scratch of AddPlanes, num_texels + kScanSlack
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
  if (dst.sorted.empty()) dst.sorted.resize(dst.num_texels + internal::kScanSlack);
  uint8_t* fresh = dst.fresh.data();
  for (uint32_t i = 0; i < src->count; ++i) {
    const uint32_t t = src->list[i];
    fresh[t] = !dst.TouchNoZero(t);
  }
  const uint32_t* order = dst.sorted.data();
  src->SortedTouched(dst.sorted.data());
  const internal::GradientKernels& kernels = internal::ActiveGradientKernels();
  auto add = [&](uint32_t begin, uint32_t end) {
    kernels.add_texels(order, begin, end, fresh, src->grad, dst.grad);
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
  out->resize(p->num_texels + internal::kScanSlack);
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

// ---------------------------------------------------------------------------------------------
// NeuralGraspnessField

absl::StatusOr<NeuralGraspnessField> NeuralGraspnessField::Create(const FieldConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  NGF_RETURN_IF_ERROR(IsaEnvironmentStatus());  // a refused NGF_ISA is an error, not ignored
  NeuralGraspnessField f;
  f.config_ = config;
  f.bounds_W_ = config.EnlargedBounds();
  for (int b = 0; b < kNumBranches; ++b) {
    f.seeded_[b] = SeededPlanes(config, b);
    f.planes_[b] = *f.seeded_[b];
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

void NeuralGraspnessField::Forward(absl::Span<const Vec3f> points_W, HeadMask heads,
                                   FieldWorkspace& workspace, FieldOutputs out) const {
  FieldWorkspace::Impl& ws = workspace.impl();
  const int n = static_cast<int>(points_W.size());
  assert(n <= kMaxTile);
  ws.n = n;
  ws.heads = heads & kAllHeads;
  if (n == 0) return;
  const internal::TileKernels& kernels = internal::ActiveTileKernels();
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
    if (src == b) {
      kernels.compute_corners(internal::PlaneMaps(planes_[b]).data(), ws.coord, n, &ws.corners[b]);
    }
    kernels.gather(planes_[b].data().data(), internal::PlaneWidths(planes_[b]).data(), n,
                   ws.corners[src], tile.features);
    const int k = decoders_[b].out_dim();
    kernels.decoder_forward(decoders_[b].params().data(), k, n, tile.features, tile.h1, tile.h2,
                            tile.out);
    kernels.activate(internal::BranchActivation(b), tile.out, k * n);
    const absl::Span<float> dst =
        b == kGeometryBranch ? out.sdf : (b == kAppearanceBranch ? out.rgb : out.grasp);
    if (!dst.empty()) {
      assert(dst.size() >= static_cast<size_t>(k * n));
      std::memcpy(dst.data(), tile.out, sizeof(float) * k * n);
    }
  }
}

void NeuralGraspnessField::Backward(FieldWorkspace& workspace, FieldOutputGrads grads,
                                    FieldGradients* out) const {
  FieldWorkspace::Impl& ws = workspace.impl();
  const int n = ws.n;
  if (n == 0) return;
  const internal::TileKernels& kernels = internal::ActiveTileKernels();
  for (int b = 0; b < kNumBranches; ++b) {
    if (!(ws.heads & (1u << b))) continue;
    const absl::Span<const float> g =
        b == kGeometryBranch ? grads.sdf : (b == kAppearanceBranch ? grads.rgb : grads.grasp);
    if (g.empty()) continue;
    const int k = decoders_[b].out_dim();
    assert(g.size() >= static_cast<size_t>(k * n));
    const FieldWorkspace::Impl::BranchTile& tile = ws.branch[b];
    kernels.activation_grad(internal::BranchActivation(b), tile.out, g.data(), ws.d_out, k * n);
    kernels.decoder_backward(decoders_[b].params().data(), out->decoder_[b].data(), k, n,
                             tile.features, tile.h1, tile.h2, ws.d_out, ws.d_h2, ws.d_h1,
                             ws.d_features);
    FieldGradients::PlaneGrad& pg = out->EnsureAllocated(b);
    internal::TouchList touch = {pg.stamp.get(), pg.list.get(), pg.count, pg.epoch};
    kernels.scatter(internal::PlaneWidths(planes_[b]).data(), n, ws.corners[ws.corner_src[b]],
                    ws.d_features, pg.grad, &touch);
    pg.count = touch.count;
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
