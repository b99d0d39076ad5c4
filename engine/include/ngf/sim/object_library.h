// The object library of the simulated benchmark: the YCB meshes listed in
// shared/data/objects/objects.json, with their splits. Object ids are the
// 0-based positions in objects.json (the GraspNet "obj_id" of our scenes).
//
// Meshes are loaded lazily and cached; each loaded object also carries its
// Embree shape (built once, instanced into every scene) and mass properties.
// Thread-safe: Get() may be called concurrently.
#ifndef NGF_SIM_OBJECT_LIBRARY_H_
#define NGF_SIM_OBJECT_LIBRARY_H_

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/geometry/ray_caster.h"

namespace ngf::sim {

enum class ObjectSplit { kSeen, kSimilar, kNovel };
const char* SplitName(ObjectSplit split);  // "seen", "similar", "novel"
absl::StatusOr<ObjectSplit> ParseSplit(const std::string& name);

struct ObjectInfo {
  int id = -1;
  std::string name;
  std::string file;  // relative to the objects folder
  ObjectSplit split = ObjectSplit::kSeen;
  double mass_kg = 0;
  Vec3d extent_m = Vec3d::Zero();
};

// A loaded object: mesh in its model frame O, its ray-casting shape and the
// centre of mass (uniform density over the enclosed volume).
struct LibraryObject {
  ObjectInfo info;
  std::shared_ptr<const TriangleMesh> mesh;
  std::shared_ptr<const geometry::MeshShape> shape;
  Vec3d center_of_mass_O = Vec3d::Zero();
};

class ObjectLibrary {
 public:
  // Reads objects.json in `objects_dir`. Errors name the file and the field.
  static absl::StatusOr<std::shared_ptr<ObjectLibrary>> Load(const std::string& objects_dir);

  const std::string& dir() const { return dir_; }
  const std::vector<ObjectInfo>& objects() const { return objects_; }
  int size() const { return static_cast<int>(objects_.size()); }
  // Ids of the objects of `split`, ascending.
  std::vector<int> IdsInSplit(ObjectSplit split) const;
  absl::StatusOr<const ObjectInfo*> Info(int id) const;
  // Loads (once) and returns the object; errors name the id or the mesh file.
  absl::StatusOr<std::shared_ptr<const LibraryObject>> Get(int id) const;

 private:
  std::string dir_;
  std::vector<ObjectInfo> objects_;
  mutable std::mutex mu_;
  mutable std::map<int, std::shared_ptr<const LibraryObject>> cache_;
};

}  // namespace ngf::sim

#endif  // NGF_SIM_OBJECT_LIBRARY_H_
