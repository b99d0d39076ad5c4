// One mapping iteration's training rays and their samples (DESIGN §3 step 2, §4): drawn from a
// window of keyframes, sampled along the ray (stratified + near the measured depth or the mesh
// hit), with the SDF-loss normalisers of the batch.
#ifndef NGF_MAPPING_TRAIN_BATCH_H_
#define NGF_MAPPING_TRAIN_BATCH_H_

#include <cstdint>
#include <vector>

#include "ngf/core/bounds.h"
#include "ngf/core/types.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/mapping/keyframes.h"
#include "ngf/render/losses.h"

namespace ngf::mapping {

struct MapperConfig;

// One training ray in W: o + t·d (d with unit camera z, so t is z-depth in metres), its
// measured depth (0 = none), targets, and its samples (samples_per_ray values of TrainBatch::t
// from first_sample, ascending).
struct TrainRay {
  Vec3f origin, direction;
  float depth = 0;
  float rgb[3] = {0, 0, 0};  // in [0, 1]
  bool has_rgb = false;
  float grasp = 0;
  bool has_grasp = false;
  float t0 = 0, t1 = 0;  // box interval
  float guide = 0;       // sampling guide: the depth, or the mesh hit (0 = none)
  uint32_t first_sample = 0;
};

struct TrainBatch {
  std::vector<TrainRay> rays;
  std::vector<float> t;  // samples, samples_per_ray per ray
  int samples_per_ray = 0;
  render::LossCounts counts;  // denominators of the batch's loss means
};

// Draws one iteration's training rays (config.rays_per_iteration spread evenly over the
// window's keyframes, pixels uniform with replacement) and their samples into *batch, from the
// stream `seed`: pixel draws from Rng(seed), the samples of ray i from Rng(DeriveSeed(seed,
// i + 1)). Rays without depth take their sampling guide from `guide` (null: none). Phase A
// (grasp_phase false) also counts the SDF-loss samples.
void DrawTrainBatch(const std::vector<Keyframe>& keyframes, const std::vector<int>& window,
                    const Bounds3f& box, const geometry::RayScene* guide,
                    const MapperConfig& config, bool grasp_phase, uint64_t seed, TrainBatch* batch);

}  // namespace ngf::mapping

#endif  // NGF_MAPPING_TRAIN_BATCH_H_
