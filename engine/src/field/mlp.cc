#include "ngf/field/mlp.h"

#include <cassert>
#include <cmath>

namespace ngf::field {

Mlp::Mlp(int out_dim) : out_dim_(out_dim), params_(NumParams(out_dim), 0.0f) {
  assert(out_dim >= 1 && out_dim <= kMaxOut);
}

void Mlp::InitPyTorchDefault(Rng& rng) {
  struct Layer {
    int w_offset, b_offset, rows, fan_in;
  };
  const Layer layers[3] = {{kW1Offset, kB1Offset, kHidden, kIn},
                           {kW2Offset, kB2Offset, kHidden, kHidden},
                           {kW3Offset, b3_offset(), out_dim_, kHidden}};
  for (const Layer& l : layers) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(l.fan_in));
    for (int i = 0; i < l.rows * l.fan_in; ++i) {
      params_[l.w_offset + i] = static_cast<float>(rng.Uniform(-bound, bound));
    }
    for (int i = 0; i < l.rows; ++i) {
      params_[l.b_offset + i] = static_cast<float>(rng.Uniform(-bound, bound));
    }
  }
}

}  // namespace ngf::field
