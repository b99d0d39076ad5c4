// The mapping loss of one tile of training rays (mapping/train_tile.h), in double precision on a
// ReferenceField, for tests: the same samples and targets, a plain volume renderer with the
// formulas of render/volume.h and the losses of render/losses.h (the sample bands from
// render::ClassifySample, which is part of the loss's definition). With head_threshold 0 and
// backward_skip 0, the gradients that TrainGeometryTile / TrainGraspnessTile add are exactly the
// derivatives of this loss (up to float rounding), and their loss terms sum to its value.
// Test-support library ngf_reference; slow (one scalar forward per sample).
#ifndef NGF_REFERENCE_TILE_LOSS_H_
#define NGF_REFERENCE_TILE_LOSS_H_

#include "ngf/mapping/train_batch.h"
#include "ngf/mapping/train_tile.h"
#include "ngf/reference/reference_field.h"

namespace ngf::reference {

// Phase A (grasp_phase false): Σ weight·term of the SDF, depth and colour terms of rays
// [r_lo, r_hi); phase B: the weighted graspness term. Denominators from batch.counts.
double TileLossReference(const ReferenceField& ref, const mapping::TrainBatch& batch, int r_lo,
                         int r_hi, const mapping::TileOptions& options, bool grasp_phase);

}  // namespace ngf::reference

#endif  // NGF_REFERENCE_TILE_LOSS_H_
