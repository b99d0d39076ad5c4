// The scene state file written by Scene::Save and read by Scene::Load.
//
// Format (little-endian, io/binary_stream.h), version 4:
//   "NGFSCENE", u32 version,
//   the SceneConfig: every MapperConfig value (FieldConfig, sampling,
//     iterations, learning rates, loss weights, window, seed, slots), the
//     FieldMeshConfig, refresh_mesh and surface_guided, in declaration order;
//   the graspness model's name (u64 length + bytes; empty = no model);
//   the mapper's RNG state (4 × u64, f64 cached normal, u8 flag);
//   u32 keyframe count, then per keyframe (mapping/keyframes.h): i32 width,
//     height; f64 fx, fy, cx, cy; f64 R (row-major 9) and t (3) of T_W_C;
//     u8 flags (1 colour, 4 graspness target); then per present image a u64
//     length and a lossless PNG: the u16 depth (0.25 mm units, 16-bit
//     grey), the colour (8-bit RGB), the u16 graspness · 65535 (16-bit grey),
//     each of the keyframe's size;
//   the field state with the Adam moments (field/field_io.h);
//   "NGFSEND!".
// The mesh is not stored: Load re-extracts it, which is deterministic, so a
// loaded scene continues training exactly as the saved one would have.
// Version 3 (before 2026-12-22) stored the images raw and the field densely;
// this build does not read it (a server logs such a file and keeps it).
#ifndef NGF_SCENE_SCENE_STATE_H_
#define NGF_SCENE_SCENE_STATE_H_

#include <cstdint>

namespace ngf::scene {

inline constexpr uint32_t kSceneStateVersion = 4;

}  // namespace ngf::scene

#endif  // NGF_SCENE_SCENE_STATE_H_
