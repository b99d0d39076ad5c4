// The small decoders of the field: Linear(64,16)-ReLU-Linear(16,16)-ReLU-Linear(16,k), no output
// activation here (the heads apply tanh / sigmoid / identity, see field.h).
//
// Parameters live in one flat float array (the same layout is used for gradients and Adam
// moments). Matrices are column-major with shape [out, in] (y = W·x + b):
//   W1 16×64 at kW1Offset, b1 16 at kB1Offset, W2 16×16 at kW2Offset, b2 16 at kB2Offset,
//   W3 k×16 at kW3Offset, b3 k at b3_offset();  W(r, c) = params[offset + c·rows + r].
#ifndef NGF_FIELD_MLP_H_
#define NGF_FIELD_MLP_H_

#include <Eigen/Core>
#include <vector>

#include "absl/types/span.h"
#include "ngf/core/random.h"
#include "ngf/field/field_config.h"
#include "ngf/field/layout.h"

namespace ngf::field {

// The layout constants (kIn, kHidden, kMaxOut, kW1Offset …, NumParams) come from MlpLayout
// (layout.h), which the per-ISA kernels read too.
class Mlp : public MlpLayout {
 public:
  // Zero parameters; 1 ≤ out_dim ≤ kMaxOut.
  explicit Mlp(int out_dim = 1);

  // PyTorch's nn.Linear default (Kaiming-uniform, a = √5): every weight and bias of a layer
  // is U(−1/√fan_in, 1/√fan_in), fan_in = 64, 16, 16. Deterministic given `rng`.
  void InitPyTorchDefault(Rng& rng);

  int out_dim() const { return out_dim_; }
  int b3_offset() const { return B3Offset(out_dim_); }
  int num_params() const { return static_cast<int>(params_.size()); }
  absl::Span<float> params() { return absl::MakeSpan(params_); }
  absl::Span<const float> params() const { return params_; }

 private:
  int out_dim_;
  std::vector<float> params_;
};

}  // namespace ngf::field

#endif  // NGF_FIELD_MLP_H_
