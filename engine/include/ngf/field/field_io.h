// Binary save/load of the whole field state: config, planes, decoders, β and (optionally) the
// Adam moments and step counters. The scene facade embeds this blob in its own file.
//
// Format (little-endian; version 2): magic "NGFFIELD", u32 version, the FieldConfig values,
// per plane set the six plane shapes, a run table (u32 count, then u32 first texel and u32
// texel count per run, ascending and disjoint) and the plane values of the runs' texels
// (texel-major, run after run); per decoder its output size and parameters, β, a u8 "has
// optimiser" flag followed by AdamOptions, the five step counters, per plane set the m and v
// moments of the same runs' texels and the decoders' moments, the β moments; then the end
// marker "NGFFEND!". The runs hold every texel whose values differ (bit for bit) from the
// planes that the stored init_std and seed give (seeded_planes.h) or whose moments are not
// all zero; the others are those seeded values with zero moments, so the state is exact and
// a field trained near the surface stores a fraction of its planes (59 % after four 1280×720
// views of GraspNet scene 100). Version 1 (every texel, no run table) is read too.
#ifndef NGF_FIELD_FIELD_IO_H_
#define NGF_FIELD_FIELD_IO_H_

#include <cstdint>
#include <istream>
#include <ostream>

#include "absl/status/status.h"
#include "ngf/field/field.h"
#include "ngf/field/sparse_adam.h"

namespace ngf::field {

inline constexpr uint32_t kFieldStateVersion = 2;

// Writes the state; `adam` may be null (no optimiser state stored). DataLoss on a stream error.
absl::Status SaveFieldState(const NeuralGraspnessField& field, const SparseAdam* adam,
                            std::ostream& out);

// Reads a state written by SaveFieldState into `field` (and `adam` if non-null). The stored
// shape-defining config values (bounds_W, bound_dividable_m, the four resolutions, channels)
// must equal field->config()'s bit for bit and every stored shape must match, or
// InvalidArgument names what differed, e.g. "field state: fine_res_m stored 0.01, field has
// 0.005". The initialisation-only values (init_std, beta_init, seed) are not compared. A bad magic,
// version or end marker, or a truncated stream is DataLoss. Nothing is modified unless the whole
// state was read. If the stream has no optimiser state, `adam` is Reset(); if it has one and `adam`
// is null, it is skipped.
absl::Status LoadFieldState(std::istream& in, NeuralGraspnessField* field, SparseAdam* adam);

}  // namespace ngf::field

#endif  // NGF_FIELD_FIELD_IO_H_
