// A scalar, obviously-correct reference of the field's forward and backward pass: one sample at
// a time, plain loops, double precision, on its own double copy of the parameters (so finite
// differences can perturb them without float rounding). Sampling follows the PyTorch
// grid_sample formulation literally: u = 2·(p − min)/(max − min) − 1, x = (u + 1)/2·(N − 1),
// clamped to [0, N − 1], corners floor(x) and min(floor(x) + 1, N − 1). Parameter and gradient
// layouts equal the fast path's (FeaturePlanes, Mlp), so they compare element by element.
// Slow; for tests and the benchmark's reference figure (test-support library ngf_reference,
// not part of the engine). Const methods are thread-safe.
#ifndef NGF_REFERENCE_REFERENCE_FIELD_H_
#define NGF_REFERENCE_REFERENCE_FIELD_H_

#include <array>
#include <vector>

#include "ngf/core/types.h"
#include "ngf/field/field.h"

namespace ngf::reference {

using field::HeadMask;
using field::kNumBranches;
using field::kPlanesPerSet;
using field::PlaneShape;

class ReferenceField {
 public:
  // Copies the parameters of `field` (planes, decoders, β) to double.
  explicit ReferenceField(const field::NeuralGraspnessField& field);

  struct Output {
    double sdf = 0;
    std::array<double, 3> rgb{};
    double grasp = 0;
  };
  // dL/d(post-activation output); heads not in the mask are ignored.
  using OutputGrad = Output;

  // Dense gradients in the parameter layouts.
  struct Gradients {
    explicit Gradients(const ReferenceField& ref);
    void Clear();
    std::array<std::vector<double>, kNumBranches> planes;
    std::array<std::vector<double>, kNumBranches> decoders;
  };

  // The 64-dim decoder input of `branch` at p_W.
  std::array<double, field::kFeatureDim> Features(int branch, const Vec3d& p_W) const;
  // Post-activation outputs of the heads in `heads` (others left 0).
  Output Forward(const Vec3d& p_W, HeadMask heads) const;
  // Adds dL/d(parameters) for the heads in `heads` into *grads.
  void Backward(const Vec3d& p_W, HeadMask heads, const OutputGrad& dout, Gradients* grads) const;

  std::vector<double>& plane(int branch) { return planes_[branch]; }
  const std::vector<double>& plane(int branch) const { return planes_[branch]; }
  std::vector<double>& decoder(int branch) { return decoders_[branch]; }
  const std::vector<double>& decoder(int branch) const { return decoders_[branch]; }
  double beta() const { return beta_; }
  double& beta() { return beta_; }

 private:
  struct Corner {
    int texel;
    double weight;
  };
  // The 4 bilinear corners of plane `plane` of `branch` at p_W.
  std::array<Corner, 4> Corners(int branch, int plane, const Vec3d& p_W) const;

  Bounds3f bounds_W_;
  std::array<std::array<PlaneShape, kPlanesPerSet>, kNumBranches> shapes_;
  std::array<std::array<uint32_t, kPlanesPerSet>, kNumBranches> offsets_;
  std::array<std::vector<double>, kNumBranches> planes_;
  std::array<std::vector<double>, kNumBranches> decoders_;
  std::array<int, kNumBranches> out_dims_{};
  double beta_ = 0;
};

}  // namespace ngf::reference

#endif  // NGF_REFERENCE_REFERENCE_FIELD_H_
