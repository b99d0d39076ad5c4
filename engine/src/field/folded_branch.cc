#include "ngf/field/folded_branch.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cassert>

#include "field/kernel_args.h"
#include "field/kernels/field_kernels.h"

namespace ngf::field {
namespace {

// Folded values per texel: one hidden layer's width.
constexpr int kFolded = Mlp::kHidden;

}  // namespace

FoldedBranch FoldedBranch::Fold(const NeuralGraspnessField& field, int branch) {
  FoldedBranch f;
  f.Update(field, branch);
  return f;
}

void FoldedBranch::Update(const NeuralGraspnessField& field, int branch) {
  assert(branch >= 0 && branch < kNumBranches);
  const FeaturePlanes& planes = field.planes(branch);
  FoldedBranch& f = *this;
  f.branch_ = branch;
  f.bounds_W_ = planes.bounds_W();
  for (int p = 0; p < kPlanesPerSet; ++p) {
    f.shapes_[p] = planes.shape(p);
    f.offsets_[p] = planes.plane_offset(p);
  }
  f.decoder_ = field.decoder(branch);
  const uint32_t texels = planes.num_texels();
  if (f.folded_.size() != static_cast<size_t>(texels) * kFolded) {
    decltype(f.folded_)().swap(f.folded_);  // release first: old and new never coexist
    f.folded_.resize(static_cast<size_t>(texels) * kFolded);
  }
  const float* w1 = f.decoder_.params().data() + Mlp::kW1Offset;
  // Two levels in plane order: texels from the first fine plane on are fine.
  static_assert(kLevels == 2);
  const uint32_t fine_start = planes.plane_offset(PlaneIndex(1, 0));
  float* dst = f.folded_.data();
  const internal::FoldedKernels& kernels = internal::ActiveFoldedKernels();
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, texels, 2048), [&](const auto& r) {
    kernels.fold(w1, fine_start, planes.data().data(), r.begin(), r.end(), dst);
  });
}

void FoldedBranch::Evaluate(absl::Span<const Vec3f> points_W, absl::Span<float> out) const {
  assert(!empty());
  assert(out.size() >= static_cast<size_t>(out_dim()) * points_W.size());
  static_assert(sizeof(Vec3f) == 3 * sizeof(float));
  const std::array<internal::PlaneMap, kPlanesPerSet> maps =
      internal::PlaneMaps(bounds_W_, shapes_, offsets_);
  const internal::FoldedView view = {maps.data(), folded_.data(), decoder_.params().data(),
                                     out_dim(), internal::BranchActivation(branch_)};
  internal::ActiveFoldedKernels().evaluate(
      view, points_W.empty() ? nullptr : points_W.data()->data(), points_W.size(), out.data());
}

}  // namespace ngf::field
