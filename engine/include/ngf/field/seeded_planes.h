// The initial plane values of a field configuration, computed once per process and shared.
//
// A fresh NeuralGraspnessField's planes of branch b are N(0, init_std²) draws from
// Rng(DeriveSeed(seed, b)) in texel-major order, over the grids that FieldConfig's enlarged
// bounds and resolutions give. They depend only on those values, so fields of one
// configuration share one copy: NeuralGraspnessField::Create copies it instead of drawing
// ~7 M normals again, and the field state file (field_io.h) stores only the texels that
// differ from it. The planes are immutable; a copy stays alive while any holder keeps its
// pointer (a field keeps its own), and an entry no one holds is freed (the cache keeps weak
// references). Thread-safe.
#ifndef NGF_FIELD_SEEDED_PLANES_H_
#define NGF_FIELD_SEEDED_PLANES_H_

#include <cstdint>
#include <memory>

#include "ngf/field/feature_planes.h"
#include "ngf/field/field_config.h"

namespace ngf::field {

// The seeded planes of `branch` (0 ≤ branch < kNumBranches) for `config` (assumed valid),
// with `init_std` and `seed` as given (a stored state may carry other values than the config
// it is loaded into).
std::shared_ptr<const FeaturePlanes> SeededPlanes(const FieldConfig& config, int branch,
                                                  float init_std, uint64_t seed);
inline std::shared_ptr<const FeaturePlanes> SeededPlanes(const FieldConfig& config, int branch) {
  return SeededPlanes(config, branch, config.init_std, config.seed);
}

}  // namespace ngf::field

#endif  // NGF_FIELD_SEEDED_PLANES_H_
