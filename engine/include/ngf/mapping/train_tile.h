// The training step of one tile of rays (DESIGN §3 step 2): decode the samples, volume-render
// the rays, evaluate the mapping losses and back-propagate them into the field's gradients.
// Mapper::RunPhase runs these on every tile of a TrainBatch, in parallel over task slots, then
// one Adam step; they are separate so that tests can check the whole mapping loss of a tile
// against a reference (tests/reference: TileLossReference) on every kernel ISA.
//
// The loss of a tile is the tile's share of the batch loss (render/losses.h): the SDF terms of
// its samples and the depth / colour / graspness errors of its rays, each divided by the
// batch's counts and weighted. Phase A trains geometry, colour and β; phase B the graspness,
// with the geometry frozen (read through a FoldedBranch).
//
// Shortcuts (MapperConfig; each is exact or bounded, tested): colour and graspness are decoded
// only at samples whose weight reaches head_weight_threshold (0: every sample); phase A skips
// the geometry backward of samples whose gradient is below geometry_backward_skip × the tile's
// mean (0: none); phase B with early_termination stops decoding a ray's geometry once it is
// opaque beyond its guide.
#ifndef NGF_MAPPING_TRAIN_TILE_H_
#define NGF_MAPPING_TRAIN_TILE_H_

#include <cstdint>

#include "ngf/field/field.h"
#include "ngf/field/folded_branch.h"
#include "ngf/mapping/train_batch.h"
#include "ngf/render/losses.h"

namespace ngf::mapping {

struct TileOptions {
  float truncation_m = 0.04f;
  render::LossWeights weights;
  float spacing_unit = 0;          // RenderRay's: MapperConfig::spacing_unit()
  float head_threshold = 1e-3f;    // MapperConfig::head_weight_threshold
  float backward_skip = 0;         // MapperConfig::geometry_backward_skip (phase A)
  bool early_termination = false;  // MapperConfig::phase_b_early_termination (phase B)
  static TileOptions FromConfig(const MapperConfig& config, bool grasp_phase);
};

// Per task slot: scratch and accumulators (one thread at a time).
struct TileSlot {
  field::FieldWorkspace ws;                // geometry at every sample (phase A)
  field::FieldWorkspace ws_aux;            // colour or graspness at the selected samples
  field::FieldGradients* grads = nullptr;  // gradients are added here (not owned)
  render::LossTerms terms;                 // loss terms are added here
  int64_t samples = 0, head_samples = 0, backward_samples = 0;
};

// Phase A on rays [r_lo, r_hi) of `batch` (at most field::kMaxTile samples): geometry and
// colour forward, render, SDF + depth + colour losses; adds dL/d(geometry and appearance
// parameters, β) to slot->grads and the loss terms to slot->terms.
void TrainGeometryTile(const field::NeuralGraspnessField& field, const TrainBatch& batch, int r_lo,
                       int r_hi, const TileOptions& options, TileSlot* slot);

// Phase B on rays [r_lo, r_hi): the geometry from `folded` (the field's geometry branch, frozen),
// graspness forward, render, graspness loss; adds dL/d(graspness parameters) to slot->grads.
void TrainGraspnessTile(const field::NeuralGraspnessField& field, const field::FoldedBranch& folded,
                        const TrainBatch& batch, int r_lo, int r_hi, const TileOptions& options,
                        TileSlot* slot);

}  // namespace ngf::mapping

#endif  // NGF_MAPPING_TRAIN_TILE_H_
