#include "ngf/sim/object_library.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/io/file.h"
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

namespace {

constexpr int64_t kMaxObjects = 10000;
constexpr double kMaxMassKg = 100;
constexpr double kMinExtentM = 1e-3;  // a graspable object, not a speck
constexpr double kMaxExtentM = 2.0;   // nor a room
constexpr int64_t kMaxMeshElements = int64_t{1} << 32;

// A mesh path relative to the objects folder: components that are names, ending in .ply.
absl::Status CheckMeshFile(const std::string& file) {
  if (file.size() < 5 || file.compare(file.size() - 4, 4, ".ply") != 0) {
    return InvalidArgument("field 'file' is '", io::EscapeForMessage(file),
                           "', expected a relative path to a .ply file");
  }
  size_t start = 0;
  while (true) {
    const size_t slash = file.find('/', start);
    const std::string part = file.substr(start, slash - start);
    NGF_RETURN_IF_ERROR(io::ValidatePathComponent(part, "component of field 'file'"));
    if (slash == std::string::npos) return absl::OkStatus();
    start = slash + 1;
  }
}

// An optional number field in (0, max].
absl::Status ReadPositive(const io::Json& o, const std::string& key, double max, double* out) {
  if (o.Find(key) == nullptr) return absl::OkStatus();
  NGF_ASSIGN_OR_RETURN(const double v, o.GetNumber(key));
  if (!(v > 0 && v <= max)) {
    return InvalidArgument("field '", key, "' is ", v, ", expected a number in (0, ", max, "]");
  }
  *out = v;
  return absl::OkStatus();
}

absl::StatusOr<ObjectInfo> ParseObject(const io::Json& o, int id) {
  if (!o.is_object()) return InvalidArgument("is ", o.type_name(), ", expected an object");
  ObjectInfo info;
  info.id = id;
  NGF_ASSIGN_OR_RETURN(info.name, o.GetString("name"));
  NGF_RETURN_IF_ERROR(io::ValidatePathComponent(info.name, "field 'name'"));
  NGF_ASSIGN_OR_RETURN(info.file, o.GetString("file"));
  NGF_RETURN_IF_ERROR(CheckMeshFile(info.file));
  NGF_ASSIGN_OR_RETURN(const std::string split, o.GetString("split"));
  auto parsed = ParseSplit(split);
  if (!parsed.ok()) return Annotate(parsed.status(), "field 'split'");
  info.split = *parsed;
  NGF_RETURN_IF_ERROR(ReadPositive(o, "mass_kg", kMaxMassKg, &info.mass_kg));
  if (o.Find("extent_m") != nullptr) {
    NGF_ASSIGN_OR_RETURN(const io::Json::Array* ext, o.GetArray("extent_m"));
    if (ext->size() != 3) {
      return InvalidArgument("field 'extent_m' has ", ext->size(), " entries, expected 3");
    }
    for (int k = 0; k < 3; ++k) {
      const io::Json& e = (*ext)[k];
      if (!e.is_number() || !(e.as_number() >= kMinExtentM && e.as_number() <= kMaxExtentM)) {
        return InvalidArgument("field 'extent_m' entry ", k, " is ", e.Dump(),
                               ", expected a number in [", kMinExtentM, ", ", kMaxExtentM, "] m");
      }
      info.extent_m[k] = e.as_number();
    }
  }
  for (const char* key : {"vertices", "faces"}) {
    if (o.Find(key) == nullptr) continue;
    NGF_ASSIGN_OR_RETURN(const int64_t n, o.GetInt64(key, 1, kMaxMeshElements));
    (key[0] == 'v' ? info.num_vertices : info.num_faces) = n;
  }
  return info;
}

// A library mesh must be an object: finite (the PLY reader checks), some faces with area, an
// extent between kMinExtentM and kMaxExtentM, and the counts and extent objects.json declares
// for it. A degenerate mesh used to be accepted and then silently replaced by the next object
// of the split in the scene generator, which found no stable pose for it.
// The geometry check of every object mesh, then the mesh against its objects.json entry.
absl::Status CheckLibraryMesh(const TriangleMesh& mesh, const ObjectInfo& info) {
  NGF_RETURN_IF_ERROR(geometry::CheckObjectMesh(mesh, kMinExtentM, kMaxExtentM));
  if (info.num_vertices > 0 && static_cast<int64_t>(mesh.vertices.size()) != info.num_vertices) {
    return InvalidArgument("mesh has ", mesh.vertices.size(), " vertices, objects.json says ",
                           info.num_vertices);
  }
  if (info.num_faces > 0 && static_cast<int64_t>(mesh.faces.size()) != info.num_faces) {
    return InvalidArgument("mesh has ", mesh.faces.size(), " faces, objects.json says ",
                           info.num_faces);
  }
  const Vec3f size = mesh.Bounds().Size();
  for (int k = 0; k < 3; ++k) {
    const double declared = info.extent_m[k];
    if (declared > 0 && std::abs(size[k] - declared) > std::max(2e-3, 0.02 * declared)) {
      return InvalidArgument("mesh extent ", size[k], " m on axis ", k,
                             " differs from objects.json extent_m ", declared, " m");
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::shared_ptr<ObjectLibrary>> ObjectLibrary::Load(const std::string& objects_dir) {
  const std::string path = objects_dir + "/objects.json";
  NGF_ASSIGN_OR_RETURN(io::Json root, io::Json::ReadFile(path));
  auto list = root.GetArray("objects");
  if (!list.ok()) return Annotate(list.status(), path);
  if (const io::Json* units = root.Find("units");
      units != nullptr && !(units->is_string() && units->as_string() == "metres")) {
    return InvalidArgument(path, ": field 'units' is ", units->Dump(), ", expected \"metres\"");
  }
  if ((*list)->empty()) return InvalidArgument(path, ": field 'objects' is empty");
  if (static_cast<int64_t>((*list)->size()) > kMaxObjects) {
    return InvalidArgument(path, ": field 'objects' has ", (*list)->size(), " entries, more than ",
                           kMaxObjects);
  }
  auto lib = std::shared_ptr<ObjectLibrary>(new ObjectLibrary());
  lib->dir_ = objects_dir;
  std::map<std::string, int> by_name;
  for (size_t i = 0; i < (*list)->size(); ++i) {
    const std::string where = absl::StrCat(path, ": objects[", i, "]");
    auto info = ParseObject((**list)[i], static_cast<int>(i));
    if (!info.ok()) return Annotate(info.status(), where);
    if (auto [it, inserted] = by_name.emplace(info->name, info->id); !inserted) {
      return InvalidArgument(where, ": field 'name' '", info->name, "' repeats objects[",
                             it->second, "]");
    }
    lib->objects_.push_back(*std::move(info));
  }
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
  const std::string file = dir_ + "/" + info->file;
  NGF_ASSIGN_OR_RETURN(TriangleMesh mesh, io::ReadPly(file));
  NGF_RETURN_IF_ERROR(Annotate(CheckLibraryMesh(mesh, *info),
                               absl::StrCat(file, " (object ", info->id, " '", info->name, "')")));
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
  if (!shape.ok()) return Annotate(shape.status(), file);
  obj->shape = *shape;
  std::lock_guard<std::mutex> lock(mu_);
  auto [it, inserted] = cache_.emplace(id, std::move(obj));
  return it->second;
}

}  // namespace ngf::sim
