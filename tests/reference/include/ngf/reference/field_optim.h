// Obviously-correct references for the field's gradient reduction and optimiser, for tests and
// benchmarks (test-support library ngf_reference, not part of the engine).
#ifndef NGF_REFERENCE_FIELD_OPTIM_H_
#define NGF_REFERENCE_FIELD_OPTIM_H_

#include "absl/types/span.h"
#include "ngf/field/field.h"
#include "ngf/field/sparse_adam.h"

namespace ngf::reference {

// The plain texel-by-texel version of field::Reduce (TouchTexel + add, then Clear): equal to
// Reduce (the same sums, touched lists in the same order) up to the sign of zeros.
void ReduceReference(absl::Span<field::FieldGradients* const> parts, field::FieldGradients* out);

// Dense Adam, one parameter at a time with the scalar formula of sparse_adam.h: every parameter
// of an active group is updated each step, with zero gradient where FieldGradients has none.
// Equal (bit for bit) to SparseAdam on parameters touched every step. Slow (touches all ~7 M
// plane floats).
class DenseAdamReference {
 public:
  DenseAdamReference(const field::NeuralGraspnessField& field, const field::AdamOptions& options)
      : options_(options), state_(field) {}
  void Step(const field::FieldGradients& grads, field::NeuralGraspnessField* field);
  field::AdamState& state() { return state_; }

 private:
  field::AdamOptions options_;
  field::AdamState state_;
};

}  // namespace ngf::reference

#endif  // NGF_REFERENCE_FIELD_OPTIM_H_
