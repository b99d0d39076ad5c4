// Weight entropy and ActiveNeRF variance reduction of one rendered ray.
#include "ngf/render/ray_uncertainty.h"

#include <algorithm>
#include <cmath>

namespace ngf::render {

double WeightEntropy(absl::Span<const float> weights) {
  double sum = 0;
  for (float w : weights) sum += std::max(0.0f, w);
  if (!(sum > 0)) return 0;
  const double norm = 1.0 / (sum + 1e-8);
  double h = 0;
  for (float w : weights) {
    const double p = std::max(0.0f, w) * norm;
    h -= p * std::log(p + 1e-8);
  }
  return h;
}

double VarianceReduction(absl::Span<const float> weights, absl::Span<const float> prior_variance) {
  double ray_variance = 0;
  for (size_t i = 0; i < weights.size(); ++i) {
    ray_variance += double(weights[i]) * weights[i] * prior_variance[i];
  }
  if (!(ray_variance > 0)) return 0;
  double gain = 0;
  for (size_t i = 0; i < weights.size(); ++i) {
    const double prior = prior_variance[i];
    const double w2 = double(weights[i]) * weights[i];
    const double posterior = 1.0 / (1.0 / prior + w2 / ray_variance);
    gain += prior - posterior;
  }
  return gain;
}

}  // namespace ngf::render
