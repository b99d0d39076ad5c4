#include "ngf/sim/graspnet_models.h"

#include <tbb/parallel_for.h>

#include <filesystem>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "ngf/core/checksum.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "ngf/io/json.h"
#include "ngf/io/obj.h"
#include "ngf/io/ply.h"
#include "ngf/io/sdf_file.h"

namespace ngf::sim {

std::string GraspNetModelDir(const std::string& root, int object_id) {
  return absl::StrFormat("%s/models/%03d", root, object_id);
}

namespace {

// What a model folder is built from: the mesh bytes and the SDF options.
io::Json ModelStamp(const TriangleMesh& mesh, const geometry::SdfOptions& sdf) {
  uint64_t h = Fnv1a64(mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3f));
  h = Fnv1a64(mesh.faces.data(), mesh.faces.size() * sizeof(Triangle), h);
  io::Json j;
  j["mesh_fnv1a64"] = absl::StrFormat("%016x", h);
  j["vertices"] = static_cast<uint64_t>(mesh.vertices.size());
  j["faces"] = static_cast<uint64_t>(mesh.faces.size());
  j["sdf_dim"] = sdf.dim;
  j["sdf_padding"] = sdf.padding;
  j["sdf_exact_band_cells"] = sdf.exact_band_cells;
  j["sdf_algorithm"] = 1;  // bump when ComputeSdf's output changes
  j["writer"] = "ngf sim export-graspnet";
  return j;
}

bool ModelFolderCurrent(const std::string& dir, const std::string& stamp) {
  for (const char* f : {"nontextured.ply", "textured.obj", "textured.sdf"}) {
    if (!std::filesystem::is_regular_file(dir + "/" + f)) return false;
  }
  auto old = io::ReadFile(dir + "/ngf_model.json", 1 << 16);
  return old.ok() && *old == stamp;
}

absl::Status WriteModelFolder(const TriangleMesh& mesh, const std::string& dir,
                              const std::string& stamp, const geometry::SdfOptions& options) {
  NGF_RETURN_IF_ERROR(io::EnsureDirectory(dir));
  NGF_RETURN_IF_ERROR(io::WritePly(dir + "/nontextured.ply", mesh));
  NGF_RETURN_IF_ERROR(io::WriteObj(dir + "/textured.obj", mesh));
  NGF_ASSIGN_OR_RETURN(const SdfGrid sdf, geometry::ComputeSdf(mesh, options));
  NGF_RETURN_IF_ERROR(io::WriteSdf(dir + "/textured.sdf", sdf));
  // Last: the stamp marks the folder complete.
  return io::WriteFileAtomic(dir + "/ngf_model.json", stamp);
}

}  // namespace

absl::StatusOr<ModelExportStats> ExportGraspNetModels(const ObjectLibrary& library,
                                                      const std::string& root,
                                                      const std::vector<int>& object_ids,
                                                      const geometry::SdfOptions& sdf) {
  const std::set<int> unique(object_ids.begin(), object_ids.end());
  const std::vector<int> ids(unique.begin(), unique.end());
  // The meshes first, serially: ObjectLibrary::Get holds a lock while it builds (with TBB),
  // which a TBB task of the loop below must not wait for.
  std::vector<std::shared_ptr<const TriangleMesh>> meshes;
  for (int id : ids) {
    auto object = library.Get(id);
    if (!object.ok()) return Annotate(object.status(), absl::StrCat("exporting model ", id));
    meshes.push_back((*object)->mesh);
  }
  // Objects in parallel: each SDF has serial steps (the sweeps) that overlap this way.
  std::vector<absl::Status> status(ids.size());
  std::vector<uint8_t> reused(ids.size(), 0);
  tbb::parallel_for(size_t{0}, ids.size(), [&](size_t k) {
    const int id = ids[k];
    const std::string dir = GraspNetModelDir(root, id);
    const std::string stamp = ModelStamp(*meshes[k], sdf).Dump(1) + "\n";
    if (ModelFolderCurrent(dir, stamp)) {
      reused[k] = 1;
      return;
    }
    const absl::Status st = WriteModelFolder(*meshes[k], dir, stamp, sdf);
    if (!st.ok()) status[k] = Annotate(st, absl::StrCat("exporting model ", id, " to ", dir));
  });
  ModelExportStats stats;
  for (size_t k = 0; k < ids.size(); ++k) {
    NGF_RETURN_IF_ERROR(status[k]);
    (reused[k] ? stats.reused : stats.written) += 1;
  }
  return stats;
}

absl::StatusOr<ModelCheck> CheckGraspNetModel(const std::string& root, int object_id) {
  const std::string dir = GraspNetModelDir(root, object_id);
  ModelCheck check;
  check.object_id = object_id;
  NGF_ASSIGN_OR_RETURN(const TriangleMesh ply, io::ReadPly(dir + "/nontextured.ply"));
  NGF_ASSIGN_OR_RETURN(const TriangleMesh obj, io::ReadObj(dir + "/textured.obj"));
  NGF_ASSIGN_OR_RETURN(const SdfGrid sdf, io::ReadSdf(dir + "/textured.sdf"));
  check.ply_vertices = ply.vertices.size();
  check.ply_faces = ply.faces.size();
  check.obj_vertices = obj.vertices.size();
  check.obj_faces = obj.faces.size();
  if (obj.faces.empty()) return InvalidArgument(dir, "/textured.obj: no faces");
  const Bounds3f a = ply.Bounds(), b = obj.Bounds();
  const float gap =
      std::max((a.min - b.min).cwiseAbs().maxCoeff(), (a.max - b.max).cwiseAbs().maxCoeff());
  if (!(gap <= 1e-3f)) {
    check.problems.push_back(absl::StrFormat(
        "textured.obj's bounding box differs from nontextured.ply's by %.4g m", gap));
  }
  auto sdf_check = geometry::CheckSdfAgainstMesh(sdf, obj);
  if (!sdf_check.ok()) return Annotate(sdf_check.status(), dir + "/textured.sdf");
  check.sdf = *sdf_check;
  for (const std::string& p : check.sdf.Problems()) check.problems.push_back("textured.sdf " + p);
  return check;
}

}  // namespace ngf::sim
