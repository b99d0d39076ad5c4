// The models/ folder of a GraspNet-1Billion root, as graspnetAPI's GraspNetEval
// reads it: models/NNN/ (NNN = the zero-padded object id the annotations use)
// holds nontextured.ply (the mesh; graspnetAPI samples its vertices for the
// collision check), textured.obj (dex-net's ObjFile reads it) and
// textured.sdf (SDFGen's text format; dex-net's SdfFile reads it, and its
// contacts are found on it).
//
// ngf writes them for its exports (ExportGraspNetModels: the library mesh as
// PLY and OBJ, geometry::ComputeSdf on SDFGen's `100 5` grid, and
// ngf_model.json recording what they were built from so a later export to
// the same root reuses them) and checks any root's, the real dataset's
// included (CheckGraspNetModel).
#ifndef NGF_SIM_GRASPNET_MODELS_H_
#define NGF_SIM_GRASPNET_MODELS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/geometry/sdf_from_mesh.h"
#include "ngf/sim/object_library.h"

namespace ngf::sim {

// What ExportGraspNetModels did.
struct ModelExportStats {
  int written = 0;  // objects whose files were (re)built
  int reused = 0;   // objects whose files were already there, built from the same mesh
};

// Writes models/NNN/{nontextured.ply, textured.obj, textured.sdf, ngf_model.json} under
// `root` for each library id in `object_ids` (duplicates ignored), every file atomically.
// An object folder is reused when all four files exist and ngf_model.json names the same
// mesh checksum and SDF options. Errors name the object and the file.
absl::StatusOr<ModelExportStats> ExportGraspNetModels(const ObjectLibrary& library,
                                                      const std::string& root,
                                                      const std::vector<int>& object_ids,
                                                      const geometry::SdfOptions& sdf = {});
// The folder of object `id`'s model files: <root>/models/NNN.
std::string GraspNetModelDir(const std::string& root, int object_id);

// The result of checking one model folder.
struct ModelCheck {
  int object_id = -1;
  size_t ply_vertices = 0, ply_faces = 0;
  size_t obj_vertices = 0, obj_faces = 0;
  geometry::SdfMeshCheck sdf;  // textured.sdf against textured.obj's mesh
  // Problems found (empty when the folder is sound): the SDF's, and an OBJ
  // whose bounding box differs from the PLY's by more than 1 mm.
  std::vector<std::string> problems;
};
// Reads models/NNN/{nontextured.ply, textured.obj, textured.sdf} of `root`
// and checks them. An unreadable or malformed file is an error naming it.
absl::StatusOr<ModelCheck> CheckGraspNetModel(const std::string& root, int object_id);

}  // namespace ngf::sim

#endif  // NGF_SIM_GRASPNET_MODELS_H_
