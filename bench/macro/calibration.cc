// MachineSpeedIndex (bench.h): the scalar reference field as a fixed CPU workload.
#include <algorithm>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/random.h"
#include "ngf/core/timer.h"
#include "ngf/field/field.h"
#include "ngf/field/reference_field.h"

namespace ngf::bench {

double MachineSpeedIndex() {
  static const field::NeuralGraspnessField* const kField = [] {
    auto f = field::NeuralGraspnessField::Create(field::FieldConfig());
    return f.ok() ? new field::NeuralGraspnessField(*std::move(f)) : nullptr;
  }();
  if (kField == nullptr) return 0;
  const field::ReferenceField ref(*kField);
  Rng rng(99);
  constexpr int kPoints = 10000;
  std::vector<Vec3d> pts(kPoints);
  const Bounds3f& box = kField->bounds_W();
  for (Vec3d& p : pts) {
    for (int a = 0; a < 3; ++a) p[a] = rng.Uniform(box.min[a], box.max[a]);
  }
  double best = 0;
  for (int round = 0; round < 3; ++round) {
    field::ReferenceField::Gradients grads(ref);
    Timer t;
    for (const Vec3d& p : pts) {
      field::ReferenceField::OutputGrad g;
      g.sdf = 1.0;
      ref.Backward(p, field::kGeometry, g, &grads);
    }
    best = std::max(best, kPoints / t.ElapsedSeconds() * 1e-6);
  }
  return best;
}

}  // namespace ngf::bench
