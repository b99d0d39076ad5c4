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
  double mass_kg = 0;              // 0: not given
  Vec3d extent_m = Vec3d::Zero();  // bounding-box size; zero: not given
  int64_t num_vertices = 0;        // declared counts, checked against the mesh; 0: not given
  int64_t num_faces = 0;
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
  // Reads objects.json in `objects_dir`. Each entry needs a "name" (a path
  // component: no separators, "..", NUL or control characters; unique), a
  // "file" (a relative .ply path of such components) and a "split"; the
  // optional "mass_kg", "extent_m", "vertices" and "faces" are range-checked
  // (and the latter three compared with the mesh when it is loaded). Errors
  // name the file, the entry, the field and the value.
  static absl::StatusOr<std::shared_ptr<ObjectLibrary>> Load(const std::string& objects_dir);

  const std::string& dir() const { return dir_; }
  const std::vector<ObjectInfo>& objects() const { return objects_; }
  int size() const { return static_cast<int>(objects_.size()); }
  // Ids of the objects of `split`, ascending.
  std::vector<int> IdsInSplit(ObjectSplit split) const;
  absl::StatusOr<const ObjectInfo*> Info(int id) const;
  // Loads (once) and returns the object; errors name the id or the mesh file.
  // A degenerate mesh (most faces without area, an extent outside 1 mm–2 m)
  // or one that disagrees with objects.json is an error, never replaced.
  absl::StatusOr<std::shared_ptr<const LibraryObject>> Get(int id) const;

 private:
  std::string dir_;
  std::vector<ObjectInfo> objects_;
  mutable std::mutex mu_;
  mutable std::map<int, std::shared_ptr<const LibraryObject>> cache_;
};

}  // namespace ngf::sim

#endif  // NGF_SIM_OBJECT_LIBRARY_H_
