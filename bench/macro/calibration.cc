// MachineSpeedIndex (bench.h): the scalar reference field as a fixed CPU workload.
#include <algorithm>
#include <vector>

#include "ngf/bench/bench.h"
#include "ngf/core/random.h"
#include "ngf/core/timer.h"
#include "ngf/field/field.h"
#include "ngf/reference/reference_field.h"

namespace ngf::bench {

double MachineSpeedIndex() {
  // A small field (coarse texels): the reference's cost per sample is its double-precision
  // arithmetic, not the plane size, and the call must not leave memory behind.
  field::FieldConfig config;
  config.fine_res_m = 0.05f;
  config.color_fine_res_m = 0.05f;
  config.coarse_res_m = 0.1f;
  config.color_coarse_res_m = 0.1f;
  absl::StatusOr<field::NeuralGraspnessField> f = field::NeuralGraspnessField::Create(config);
  if (!f.ok()) return 0;
  const reference::ReferenceField ref(*f);
  Rng rng(99);
  constexpr int kPoints = 10000;
  std::vector<Vec3d> pts(kPoints);
  const Bounds3f& box = f->bounds_W();
  for (Vec3d& p : pts) {
    for (int a = 0; a < 3; ++a) p[a] = rng.Uniform(box.min[a], box.max[a]);
  }
  double best = 0;
  for (int round = 0; round < 3; ++round) {
    reference::ReferenceField::Gradients grads(ref);
    Timer t;
    for (const Vec3d& p : pts) {
      reference::ReferenceField::OutputGrad g;
      g.sdf = 1.0;
      ref.Backward(p, field::kGeometry, g, &grads);
    }
    best = std::max(best, kPoints / t.ElapsedSeconds() * 1e-6);
  }
  return best;
}

}  // namespace ngf::bench
