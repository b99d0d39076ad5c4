// Binary save/load of the whole field state: config, planes, decoders, β and (optionally) the
// Adam moments and step counters. The scene facade embeds this blob in its own file.
//
// Format (little-endian; version 1): magic "NGFFIELD", u32 version, the FieldConfig values,
// per plane set the six plane shapes and the plane values (texel-major), per decoder its
// output size and parameters, β, a u8 "has optimiser" flag followed by AdamOptions, the five
// step counters and all moments, then the end marker "NGFFEND!".
#ifndef NGF_FIELD_FIELD_IO_H_
#define NGF_FIELD_FIELD_IO_H_

#include <cstdint>
#include <istream>
#include <ostream>

#include "absl/status/status.h"
#include "ngf/field/field.h"
#include "ngf/field/sparse_adam.h"

namespace ngf::field {

inline constexpr uint32_t kFieldStateVersion = 1;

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
