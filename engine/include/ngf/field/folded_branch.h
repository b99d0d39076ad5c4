// Fast inference for one branch of a field whose parameters are not changing: the decoder's
// first layer folded into the planes.
//
// Bilinear sampling, the sum over a level's three planes and the decoder's first layer are all
// linear, so W1·f(p) + b1 = b1 + Σ_level Σ_plane bilinear(W1_level·texels)(p), where W1_level
// is the 16 × 32 block of W1 that reads that level's channels. Folding replaces every texel's
// 32 channels by its 16 values W1_level·t once; an evaluation then gathers 16 floats per corner
// instead of 32 and skips the 64 → 16 product, then runs layers 2 and 3 and the head's
// activation as NeuralGraspnessField::Forward does. The result equals Forward up to float
// rounding (summation order; tested to 1e-5 on every head).
//
// A FoldedBranch is a snapshot: it reflects the field when Fold ran and knows nothing of later
// changes. The mapper folds the geometry after phase A (it is frozen for phase B, the mesh
// refresh and Render until the next Observe); Render folds locally only when the mapper's fold
// is not current.
//
// Memory: 16 floats per texel (half the branch's planes: 4.7 MB for the default geometry set).
// Thread safety: Evaluate is const and may run concurrently; Fold reads the field only.
#ifndef NGF_FIELD_FOLDED_BRANCH_H_
#define NGF_FIELD_FOLDED_BRANCH_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/types.h"
#include "ngf/field/feature_planes.h"
#include "ngf/field/field.h"
#include "ngf/field/mlp.h"

namespace ngf::field {

class FoldedBranch {
 public:
  FoldedBranch() = default;  // empty: Evaluate must not be called

  // Snapshot of `branch` (kGeometryBranch, kAppearanceBranch or kGraspnessBranch) of `field`.
  // Cost O(texels × 32 × 16) multiply-adds, TBB-parallel over texels: < 1 ms for a default set
  // on 2 cores when Update reuses the storage, ≈ 9 ms cold (page faults of a new buffer).
  static FoldedBranch Fold(const NeuralGraspnessField& field, int branch);
  // Refolds in place from `field`'s current `branch`, reusing the storage when the texel count
  // is unchanged (no allocation or page faults then: for the mapper, which refolds every view).
  void Update(const NeuralGraspnessField& field, int branch);

  bool empty() const { return folded_.empty(); }
  int branch() const { return branch_; }
  // Values per sample of the head: 1 (sdf, graspness) or 3 (rgb).
  int out_dim() const { return decoder_.out_dim(); }

  // The head's outputs at points_W (metres in W, any number of points; out holds out_dim()·n
  // floats, rgb interleaved as in FieldOutputs), post-activation like Forward: tanh for the
  // geometry, sigmoid for the colour, none for the graspness. Points outside the box read the
  // clamped border, NaN coordinates read texel 0 (the sampling contract of feature_planes.h).
  // Allocates nothing.
  void Evaluate(absl::Span<const Vec3f> points_W, absl::Span<float> out) const;

  size_t bytes() const { return folded_.size() * sizeof(float); }

 private:
  int branch_ = kGeometryBranch;
  Bounds3f bounds_W_;
  std::array<PlaneShape, kPlanesPerSet> shapes_{};
  std::array<uint32_t, kPlanesPerSet> offsets_{};
  // Texel t's 16 folded values at folded_[16·t]; same set-wide texel indices as the planes.
  std::vector<float, detail::CacheAlignedAllocator<float>> folded_;
  Mlp decoder_;  // layers 2 and 3 are read from here (W1 is folded in; b1 is used)
};

}  // namespace ngf::field

#endif  // NGF_FIELD_FOLDED_BRANCH_H_
