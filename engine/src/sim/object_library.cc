#include "ngf/sim/object_library.h"

#include "ngf/core/status.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/io/json.h"
#include "ngf/io/ply.h"

namespace ngf::sim {

const char* SplitName(ObjectSplit split) {
  switch (split) {
    case ObjectSplit::kSeen:
      return "seen";
    case ObjectSplit::kSimilar:
      return "similar";
    case ObjectSplit::kNovel:
      return "novel";
  }
  return "?";
}

absl::StatusOr<ObjectSplit> ParseSplit(const std::string& name) {
  if (name == "seen") return ObjectSplit::kSeen;
  if (name == "similar") return ObjectSplit::kSimilar;
  if (name == "novel") return ObjectSplit::kNovel;
  return InvalidArgument("unknown object split '", name, "' (expected seen, similar or novel)");
}

absl::StatusOr<std::shared_ptr<ObjectLibrary>> ObjectLibrary::Load(const std::string& objects_dir) {
  const std::string path = objects_dir + "/objects.json";
  NGF_ASSIGN_OR_RETURN(io::Json root, io::Json::ReadFile(path));
  NGF_ASSIGN_OR_RETURN(const io::Json::Array* list, root.GetArray("objects"));
  auto lib = std::shared_ptr<ObjectLibrary>(new ObjectLibrary());
  lib->dir_ = objects_dir;
  for (size_t i = 0; i < list->size(); ++i) {
    const io::Json& o = (*list)[i];
    const std::string where = absl::StrCat(path, ": objects[", i, "]");
    if (!o.is_object()) return InvalidArgument(where, " is not an object");
    ObjectInfo info;
    info.id = static_cast<int>(i);
    auto name = o.GetString("name");
    if (!name.ok()) return Annotate(name.status(), where);
    info.name = *name;
    auto file = o.GetString("file");
    if (!file.ok()) return Annotate(file.status(), where);
    info.file = *file;
    auto split = o.GetString("split");
    if (!split.ok()) return Annotate(split.status(), where);
    auto parsed = ParseSplit(*split);
    if (!parsed.ok()) return Annotate(parsed.status(), where + " field 'split'");
    info.split = *parsed;
    if (auto mass = o.GetNumber("mass_kg"); mass.ok()) info.mass_kg = *mass;
    if (auto ext = o.GetArray("extent_m"); ext.ok() && (*ext)->size() == 3) {
      for (int k = 0; k < 3; ++k) {
        if ((**ext)[k].is_number()) info.extent_m[k] = (**ext)[k].as_number();
      }
    }
    lib->objects_.push_back(std::move(info));
  }
  if (lib->objects_.empty()) return InvalidArgument(path, ": field 'objects' is empty");
  return lib;
}

std::vector<int> ObjectLibrary::IdsInSplit(ObjectSplit split) const {
  std::vector<int> ids;
  for (const auto& o : objects_) {
    if (o.split == split) ids.push_back(o.id);
  }
  return ids;
}

absl::StatusOr<const ObjectInfo*> ObjectLibrary::Info(int id) const {
  if (id < 0 || id >= size()) {
    return OutOfRange("object id ", id, " out of range [0, ", size() - 1, "] of ", dir_,
                      "/objects.json");
  }
  return &objects_[id];
}

absl::StatusOr<std::shared_ptr<const LibraryObject>> ObjectLibrary::Get(int id) const {
  NGF_ASSIGN_OR_RETURN(const ObjectInfo* info, Info(id));
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = cache_.find(id);
    if (it != cache_.end()) return it->second;
  }
  // Load outside the lock; a concurrent loader of the same id wastes work but is harmless.
  NGF_ASSIGN_OR_RETURN(TriangleMesh mesh, io::ReadPly(dir_ + "/" + info->file));
  if (mesh.faces.empty()) return InvalidArgument(dir_, "/", info->file, ": mesh has no faces");
  auto obj = std::make_shared<LibraryObject>();
  obj->info = *info;
  Vec3d com;
  const double volume = geometry::EnclosedVolume(mesh, &com);
  if (!(volume > 0) || !com.allFinite()) {
    // Open or inconsistently oriented mesh: fall back to the vertex centroid.
    com.setZero();
    for (const Vec3f& v : mesh.vertices) com += v.cast<double>();
    com /= static_cast<double>(mesh.vertices.size());
  }
  obj->center_of_mass_O = com;
  obj->mesh = std::make_shared<const TriangleMesh>(std::move(mesh));
  auto shape = geometry::MeshShape::Create(obj->mesh);
  if (!shape.ok()) return Annotate(shape.status(), dir_ + "/" + info->file);
  obj->shape = *shape;
  std::lock_guard<std::mutex> lock(mu_);
  auto [it, inserted] = cache_.emplace(id, std::move(obj));
  return it->second;
}

}  // namespace ngf::sim
