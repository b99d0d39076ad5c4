#include "ngf/reference/tile_loss.h"

#include <cmath>
#include <vector>

namespace ngf::reference {
namespace {

// δ_i (render/volume.h): 1 with spacing_unit 0, else the cell length between the midpoints to
// the neighbours (the full gap at either end), a negative gap counting as 0.
double Spacing(const std::vector<double>& t, size_t i, double spacing_unit) {
  const size_t n = t.size();
  if (spacing_unit <= 0 || n < 2) return 1.0;
  const double d =
      i == 0 ? t[1] - t[0] : (i + 1 == n ? t[i] - t[i - 1] : 0.5 * (t[i + 1] - t[i - 1]));
  return std::max(d, 0.0) / spacing_unit;
}

// w_i = α_i·T_i, α_i = 1 − exp(−β·sigmoid(−β·s_i)·δ_i), T_i = Π_{j<i} (1 − α_j + 1e−10).
std::vector<double> Weights(const std::vector<double>& t, const std::vector<double>& s, double beta,
                            double spacing_unit) {
  std::vector<double> w(t.size());
  double T = 1.0;
  for (size_t i = 0; i < t.size(); ++i) {
    const double sig = 1.0 / (1.0 + std::exp(beta * s[i]));
    const double alpha = 1.0 - std::exp(-beta * sig * Spacing(t, i, spacing_unit));
    w[i] = alpha * T;
    T *= 1.0 - alpha + 1e-10;
  }
  return w;
}

}  // namespace

double TileLossReference(const ReferenceField& ref, const mapping::TrainBatch& batch, int r_lo,
                         int r_hi, const mapping::TileOptions& o, bool grasp_phase) {
  const render::LossCounts& counts = batch.counts;
  const render::LossWeights& lw = o.weights;
  const double tau = o.truncation_m;
  double loss = 0;
  for (int r = r_lo; r < r_hi; ++r) {
    const mapping::TrainRay& tr = batch.rays[r];
    const int spr = batch.samples_per_ray;
    std::vector<double> t(spr), s(spr), g(spr);
    std::vector<std::array<double, 3>> rgb(spr);
    const field::HeadMask heads =
        field::kGeometry | (grasp_phase ? field::kGraspness : field::kColor);
    for (int i = 0; i < spr; ++i) {
      const float ti = batch.t[tr.first_sample + i];
      t[i] = ti;
      // The sample point as the fast path forms it (float), then in double.
      const Vec3f p = tr.origin + ti * tr.direction;
      const ReferenceField::Output out = ref.Forward(p.cast<double>(), heads);
      s[i] = out.sdf;
      rgb[i] = out.rgb;
      g[i] = out.grasp;
    }
    const std::vector<double> w = Weights(t, s, ref.beta(), o.spacing_unit);
    double depth = 0, grasp = 0, color[3] = {0, 0, 0};
    for (int i = 0; i < spr; ++i) {
      depth += w[i] * t[i];
      grasp += w[i] * g[i];
      for (int c = 0; c < 3; ++c) color[c] += w[i] * rgb[i][c];
    }
    if (grasp_phase) {
      if (tr.has_grasp) {
        const double e = grasp - tr.grasp;
        loss += lw.graspness * e * e / static_cast<double>(counts.grasp_rays);
      }
      continue;
    }
    if (tr.depth > 0) {
      for (int i = 0; i < spr; ++i) {
        const float ti = batch.t[tr.first_sample + i];
        switch (render::ClassifySample(ti, tr.depth, o.truncation_m)) {
          case render::SampleKind::kFreeSpace:
            loss +=
                lw.free_space * (s[i] - 1) * (s[i] - 1) / static_cast<double>(counts.free_space);
            break;
          case render::SampleKind::kCenter: {
            const double e = t[i] + s[i] * tau - tr.depth;
            loss += lw.sdf_center * e * e / static_cast<double>(counts.center);
            break;
          }
          case render::SampleKind::kTail: {
            const double e = t[i] + s[i] * tau - tr.depth;
            loss += lw.sdf_tail * e * e / static_cast<double>(counts.tail);
            break;
          }
          case render::SampleKind::kNone:
            break;
        }
      }
      const double e = depth - tr.depth;
      loss += lw.depth * e * e / static_cast<double>(counts.depth_rays);
    }
    if (tr.has_rgb) {
      for (int c = 0; c < 3; ++c) {
        const double e = color[c] - tr.rgb[c];
        loss += lw.color * e * e / (3.0 * static_cast<double>(counts.color_rays));
      }
    }
  }
  return loss;
}

}  // namespace ngf::reference
