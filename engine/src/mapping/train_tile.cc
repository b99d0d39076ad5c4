#include "ngf/mapping/train_tile.h"

#include <algorithm>
#include <cmath>

#include "ngf/mapping/mapper.h"
#include "ngf/render/volume.h"

namespace ngf::mapping {
namespace {

using field::kMaxTile;

// One tile's samples and their decoded values, ray-major (ray r's samples at
// (r − r_lo)·spr …).
struct Tile {
  int r_lo = 0, r_hi = 0, spr = 0, n = 0;
  Vec3f pts[kMaxTile];
  float sdf[kMaxTile];
  float w[kMaxTile];
  float aux[3 * kMaxTile];  // colour (3 per sample) or graspness (1), 0 where not decoded
  int sel[kMaxTile];        // the samples whose colour / graspness is decoded
  int m = 0;

  absl::Span<const float> t(const TrainBatch& b, int r) const {
    return absl::MakeConstSpan(b.t).subspan(b.rays[r].first_sample, spr);
  }
  int offset(int r) const { return (r - r_lo) * spr; }
};

void InitTile(const TrainBatch& batch, int r_lo, int r_hi, Tile* tile) {
  tile->r_lo = r_lo;
  tile->r_hi = r_hi;
  tile->spr = batch.samples_per_ray;
  tile->n = (r_hi - r_lo) * tile->spr;
  for (int r = r_lo; r < r_hi; ++r) {
    const TrainRay& tr = batch.rays[r];
    for (int i = 0; i < tile->spr; ++i) {
      tile->pts[tile->offset(r) + i] = tr.origin + batch.t[tr.first_sample + i] * tr.direction;
    }
  }
}

// The weights of ray r from the decoded sdf.
void RayWeights(const TrainBatch& batch, int r, float beta, const TileOptions& o, Tile* tile) {
  const int off = tile->offset(r);
  render::RenderRay(tile->t(batch, r), absl::MakeConstSpan(tile->sdf + off, tile->spr), {}, {},
                    beta, o.spacing_unit, absl::MakeSpan(tile->w + off, tile->spr));
}

// Phase B's geometry (MapperConfig::phase_b_early_termination): first the samples up to τ
// behind each ray's guide, then the rest only of rays whose transmittance there is still
// ≥ head_threshold. Past that point every weight is < the threshold, so those samples never
// reach the graspness head: the result is the same. Writes sdf and weights; returns the
// number of samples whose geometry was evaluated.
int EarlyTerminatedGeometry(const field::FoldedBranch& folded, const TrainBatch& batch, float beta,
                            const TileOptions& o, Tile* tile) {
  const int spr = tile->spr;
  Vec3f sel_pts[kMaxTile];
  int keep[kMaxTile], prefix[kMaxTile];
  float part[kMaxTile];
  int np = 0;
  for (int r = tile->r_lo; r < tile->r_hi; ++r) {
    const TrainRay& tr = batch.rays[r];
    const int off = tile->offset(r);
    const float* ts = batch.t.data() + tr.first_sample;
    const int pr =
        tr.guide > 0
            ? static_cast<int>(std::upper_bound(ts, ts + spr, tr.guide + o.truncation_m) - ts)
            : spr;
    prefix[r - tile->r_lo] = pr;
    for (int i = 0; i < spr; ++i) {
      if (i < pr) {
        sel_pts[np] = tile->pts[off + i];
        keep[np++] = off + i;
      } else {
        tile->sdf[off + i] = 1.0f;  // placeholder: free space
      }
    }
  }
  folded.Evaluate(absl::MakeConstSpan(sel_pts, np), absl::MakeSpan(part, np));
  for (int j = 0; j < np; ++j) tile->sdf[keep[j]] = part[j];
  int ns = 0;
  bool more[kMaxTile];
  for (int r = tile->r_lo; r < tile->r_hi; ++r) {
    const int off = tile->offset(r), pr = prefix[r - tile->r_lo];
    RayWeights(batch, r, beta, o, tile);
    double absorbed = 0;
    for (int i = 0; i < pr; ++i) absorbed += tile->w[off + i];
    more[r - tile->r_lo] = pr < spr && 1.0 - absorbed >= o.head_threshold;
    if (!more[r - tile->r_lo]) continue;
    for (int i = pr; i < spr; ++i) {
      sel_pts[ns] = tile->pts[off + i];
      keep[ns++] = off + i;
    }
  }
  if (ns > 0) {
    folded.Evaluate(absl::MakeConstSpan(sel_pts, ns), absl::MakeSpan(part, ns));
    for (int j = 0; j < ns; ++j) tile->sdf[keep[j]] = part[j];
    for (int r = tile->r_lo; r < tile->r_hi; ++r) {
      if (more[r - tile->r_lo]) RayWeights(batch, r, beta, o, tile);
    }
  }
  return np + ns;
}

// Decodes `head` (kColor or kGraspness) at the samples whose weight reaches the threshold into
// tile->aux (zeros elsewhere); keeps the Forward in `ws` for the backward.
void DecodeHead(const field::NeuralGraspnessField& field, field::HeadMask head, float thr,
                field::FieldWorkspace& ws, Tile* tile) {
  const int dim = head == field::kColor ? 3 : 1;
  tile->m = 0;
  for (int i = 0; i < tile->n; ++i) {
    if (thr <= 0 || tile->w[i] >= thr) tile->sel[tile->m++] = i;
  }
  std::fill(tile->aux, tile->aux + dim * tile->n, 0.0f);
  if (tile->m == 0) return;
  Vec3f sel_pts[kMaxTile];
  float out[3 * kMaxTile];
  for (int j = 0; j < tile->m; ++j) sel_pts[j] = tile->pts[tile->sel[j]];
  field::FieldOutputs fo;
  (head == field::kColor ? fo.rgb : fo.grasp) = absl::MakeSpan(out, dim * tile->m);
  field.Forward(absl::MakeConstSpan(sel_pts, tile->m), head, ws, fo);
  for (int j = 0; j < tile->m; ++j) {
    for (int c = 0; c < dim; ++c) tile->aux[dim * tile->sel[j] + c] = out[dim * j + c];
  }
}

// Back-propagates per-sample head gradients d_full (dim per sample) through the head's Forward
// in `ws` (the selected samples only).
void BackwardHead(const field::NeuralGraspnessField& field, field::HeadMask head,
                  const float* d_full, const Tile& tile, field::FieldWorkspace& ws,
                  field::FieldGradients* grads) {
  if (tile.m == 0) return;
  const int dim = head == field::kColor ? 3 : 1;
  float d_sel[3 * kMaxTile];
  for (int j = 0; j < tile.m; ++j) {
    for (int c = 0; c < dim; ++c) d_sel[dim * j + c] = d_full[dim * tile.sel[j] + c];
  }
  field::FieldOutputGrads dg;
  (head == field::kColor ? dg.rgb : dg.grasp) = absl::MakeConstSpan(d_sel, dim * tile.m);
  field.Backward(ws, dg, grads);
}

// Phase A's losses of ray r: the SDF terms, depth and colour errors; their gradients through
// the renderer into d_sdf, d_rgb (this ray's samples) and the returned dL/dβ.
float GeometryRayLoss(const TrainBatch& batch, int r, float beta, const TileOptions& o,
                      const Tile& tile, render::LossTerms* terms, float* d_sdf, float* d_rgb) {
  const TrainRay& tr = batch.rays[r];
  const int off = tile.offset(r), spr = tile.spr;
  const absl::Span<const float> ts = tile.t(batch, r);
  const absl::Span<const float> s_ray(tile.sdf + off, spr);
  const absl::Span<const float> rgb_ray(tile.aux + 3 * off, 3 * spr);
  const absl::Span<const float> w_ray(tile.w + off, spr);
  // The weights from the selection pass; only the composite is new.
  const render::RayRender rr = render::CompositeRay(ts, w_ray, rgb_ray, {});
  render::AccumulateSdfLoss(ts, s_ray, tr.depth, o.truncation_m, batch.counts, o.weights, terms,
                            absl::MakeSpan(d_sdf + off, spr));
  render::RayRenderGrad g;
  if (tr.depth > 0) {
    g.depth = render::SquaredErrorGrad(rr.depth, tr.depth, batch.counts.depth_rays, o.weights.depth,
                                       &terms->depth);
  }
  if (tr.has_rgb) {
    for (int c = 0; c < 3; ++c) {
      g.rgb[c] = render::SquaredErrorGrad(rr.rgb[c], tr.rgb[c], 3 * batch.counts.color_rays,
                                          o.weights.color, &terms->color);
    }
  }
  float ds_render[kMaxTile];
  const float d_beta = render::RenderRayBackward(
      ts, s_ray, rgb_ray, {}, beta, o.spacing_unit, w_ray, g, absl::MakeSpan(ds_render, spr),
      absl::MakeSpan(d_rgb + 3 * off, 3 * spr), absl::Span<float>());
  for (int i = 0; i < spr; ++i) d_sdf[off + i] += ds_render[i];
  return d_beta;
}

// The geometry backward of phase A, skipping samples whose pre-tanh gradient is below
// skip × the tile's mean (MapperConfig::geometry_backward_skip). A non-finite gradient keeps
// every sample (it must not vanish silently into a skip). Returns the samples back-propagated.
int BackwardGeometry(const field::NeuralGraspnessField& field, const Tile& tile, float skip,
                     float* d_sdf, TileSlot* slot) {
  const int n = tile.n;
  int nb = n;
  if (skip > 0) {
    float g[kMaxTile];
    double mass = 0;
    for (int i = 0; i < n; ++i) {
      g[i] = std::abs(d_sdf[i]) * (1.0f - tile.sdf[i] * tile.sdf[i]);
      mass += g[i];
    }
    if (std::isfinite(mass)) {
      const float cut = static_cast<float>(skip * mass / n);
      int keep[kMaxTile];
      nb = 0;
      for (int i = 0; i < n; ++i) {
        if (g[i] >= cut && g[i] > 0) {
          keep[nb] = i;
          d_sdf[nb++] = d_sdf[i];
        }
      }
      if (nb < n) slot->ws.Compact(absl::MakeConstSpan(keep, nb));
    }
  }
  field.Backward(slot->ws, {absl::MakeConstSpan(d_sdf, nb), {}, {}}, slot->grads);
  return nb;
}

}  // namespace

TileOptions TileOptions::FromConfig(const MapperConfig& config, bool grasp_phase) {
  TileOptions o;
  o.truncation_m = config.truncation_m;
  o.weights = config.weights;
  o.spacing_unit = config.spacing_unit();
  o.head_threshold = config.head_weight_threshold;
  o.backward_skip = grasp_phase ? 0.0f : config.geometry_backward_skip;
  o.early_termination =
      grasp_phase && config.head_weight_threshold > 0 && config.phase_b_early_termination;
  return o;
}

void TrainGeometryTile(const field::NeuralGraspnessField& field, const TrainBatch& batch, int r_lo,
                       int r_hi, const TileOptions& o, TileSlot* slot) {
  Tile tile;
  InitTile(batch, r_lo, r_hi, &tile);
  const float beta = field.beta();
  field.Forward(absl::MakeConstSpan(tile.pts, tile.n), field::kGeometry, slot->ws,
                {absl::MakeSpan(tile.sdf, tile.n), {}, {}});
  for (int r = r_lo; r < r_hi; ++r) RayWeights(batch, r, beta, o, &tile);
  DecodeHead(field, field::kColor, o.head_threshold, slot->ws_aux, &tile);
  slot->samples += tile.n;
  slot->head_samples += tile.m;
  float d_sdf[kMaxTile], d_rgb[3 * kMaxTile];
  std::fill(d_sdf, d_sdf + tile.n, 0.0f);
  float d_beta = 0;
  for (int r = r_lo; r < r_hi; ++r) {
    d_beta += GeometryRayLoss(batch, r, beta, o, tile, &slot->terms, d_sdf, d_rgb);
  }
  slot->backward_samples += BackwardGeometry(field, tile, o.backward_skip, d_sdf, slot);
  slot->grads->beta_grad() += d_beta;
  BackwardHead(field, field::kColor, d_rgb, tile, slot->ws_aux, slot->grads);
}

void TrainGraspnessTile(const field::NeuralGraspnessField& field, const field::FoldedBranch& folded,
                        const TrainBatch& batch, int r_lo, int r_hi, const TileOptions& o,
                        TileSlot* slot) {
  Tile tile;
  InitTile(batch, r_lo, r_hi, &tile);
  const float beta = field.beta();
  int evaluated = tile.n;
  if (o.early_termination) {
    evaluated = EarlyTerminatedGeometry(folded, batch, beta, o, &tile);
  } else {
    folded.Evaluate(absl::MakeConstSpan(tile.pts, tile.n), absl::MakeSpan(tile.sdf, tile.n));
    for (int r = r_lo; r < r_hi; ++r) RayWeights(batch, r, beta, o, &tile);
  }
  DecodeHead(field, field::kGraspness, o.head_threshold, slot->ws_aux, &tile);
  slot->samples += evaluated;
  slot->head_samples += tile.m;
  // Geometry and β are frozen: only dL/dg_i = dL/dĝ·w_i is needed (what RenderRayBackward would
  // give for the graspness).
  float d_grasp[kMaxTile];
  for (int r = r_lo; r < r_hi; ++r) {
    const TrainRay& tr = batch.rays[r];
    const int off = tile.offset(r), spr = tile.spr;
    const render::RayRender rr =
        render::CompositeRay(tile.t(batch, r), absl::MakeConstSpan(tile.w + off, spr), {},
                             absl::MakeConstSpan(tile.aux + off, spr));
    float g = 0;
    if (tr.has_grasp) {
      g = render::SquaredErrorGrad(rr.graspness, tr.grasp, batch.counts.grasp_rays,
                                   o.weights.graspness, &slot->terms.graspness);
    }
    for (int i = 0; i < spr; ++i) d_grasp[off + i] = g * tile.w[off + i];
  }
  BackwardHead(field, field::kGraspness, d_grasp, tile, slot->ws_aux, slot->grads);
}

}  // namespace ngf::mapping
