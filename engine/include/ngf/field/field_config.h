// Configuration of the Neural Graspness Field (DESIGN §4; reference/activengf_eslam.md §1).
//
// All lengths are metres in the table frame W (origin at the table-top centre, z up). The
// defaults follow the released ActiveNGF GraspNet config: bounds x,y ∈ [−0.5, 0.5],
// z ∈ [−0.01, 0.3], enlarged to x,y ∈ [−0.5, 0.55], z ∈ [−0.01, 0.34]; planes of 0.05 m
// (coarse) and 0.005 m (fine), 32 channels, N(0, 0.01) initialisation, β = 10.
#ifndef NGF_FIELD_FIELD_CONFIG_H_
#define NGF_FIELD_FIELD_CONFIG_H_

#include <cstdint>

#include "absl/status/status.h"
#include "ngf/core/bounds.h"
#include "ngf/core/types.h"
#include "ngf/field/layout.h"

namespace ngf::field {

struct FieldConfig {
  // Workspace box in W before enlargement (ESLAM `mapping.bound`).
  Bounds3f bounds_W{Vec3f(-0.5f, -0.5f, -0.01f), Vec3f(0.5f, 0.5f, 0.3f)};
  // The box's max is pushed out per axis to
  //   max = (int((max − min) / bound_dividable_m) + 1) · bound_dividable_m + min
  // computed in float32 (the +1 is always added), see EnlargedBounds().
  float bound_dividable_m = 0.05f;
  // Texel sizes of the geometry and graspness planes (ESLAM `planes_res`).
  float coarse_res_m = 0.05f;
  float fine_res_m = 0.005f;
  // Texel sizes of the appearance planes (ESLAM `c_planes_res`).
  float color_coarse_res_m = 0.05f;
  float color_fine_res_m = 0.005f;
  // Channels per texel; must be kChannels.
  int channels = kChannels;
  // Plane values are drawn from N(0, init_std²).
  float init_std = 0.01f;
  // Initial value of the learnable sharpness β of the density σ = β·sigmoid(−β·s).
  float beta_init = 10.0f;
  // Seeds the plane and decoder initialisation (each plane set and decoder has its own
  // derived stream, so the values do not depend on the other sets' sizes).
  uint64_t seed = 1;

  // OK, or InvalidArgument naming the offending field and value, e.g.
  // "FieldConfig.fine_res_m=-1: must be finite and > 0".
  absl::Status Validate() const;

  // The enlarged box in which plane coordinates are normalised to [−1, 1]; min is unchanged.
  Bounds3f EnlargedBounds() const;

  // Texels per axis (Nx, Ny, Nz) for a texel size: int(len / res_m) in float32, len being the
  // enlarged box's side. The xy plane is Nx wide and Ny high, xz is Nx × Nz, yz is Ny × Nz.
  Vec3i GridShape(float res_m) const;

  // Plane floats of a field with this config (every branch, both levels): what a field state
  // file must hold at least, checked before a loader allocates the field.
  uint64_t NumPlaneValues() const;
};

}  // namespace ngf::field

#endif  // NGF_FIELD_FIELD_CONFIG_H_
