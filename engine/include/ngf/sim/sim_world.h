// A generated scene made renderable: the table box and every object instanced
// into one Embree RayScene. Geometry id of a hit = GraspNet label value:
// 0 = table, object id + 1 = object. Immutable and thread-safe after Create().
#ifndef NGF_SIM_SIM_WORLD_H_
#define NGF_SIM_SIM_WORLD_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/sim/object_library.h"
#include "ngf/sim/scene_generator.h"

namespace ngf::sim {

// The table of the GraspNet evaluation: x, y ∈ [−0.5, 0.5], z ∈ [−0.05, 0] in W.
inline constexpr float kTableHalfSize = 0.5f;
inline constexpr float kTableThickness = 0.05f;

class SimWorld {
 public:
  static absl::StatusOr<std::shared_ptr<const SimWorld>> Create(
      std::shared_ptr<const ObjectLibrary> library, const SimScene& scene);

  const SimScene& scene() const { return scene_; }
  const ObjectLibrary& library() const { return *library_; }
  const geometry::RayScene& ray_scene() const { return *ray_scene_; }
  const TriangleMesh& table_mesh() const { return *table_; }
  // The loaded object for a hit's geometry id (nullptr for the table / misses).
  const LibraryObject* ObjectForGeometry(uint32_t geometry_id) const;
  // Albedo at a hit (vertex colours interpolated; procedural texture on the table).
  Vec3f Albedo(uint32_t geometry_id, uint32_t primitive_id, const Vec2f& uv,
               const Vec3f& point_W) const;
  // All objects (and optionally the table) merged in W with vertex colours.
  TriangleMesh SceneMesh(bool include_table = true) const;

 private:
  SimWorld() = default;
  std::shared_ptr<const ObjectLibrary> library_;
  SimScene scene_;
  std::vector<std::shared_ptr<const LibraryObject>> by_geometry_;  // index = geometry id
  std::shared_ptr<const TriangleMesh> table_;
  std::shared_ptr<const geometry::RayScene> ray_scene_;
};

}  // namespace ngf::sim

#endif  // NGF_SIM_SIM_WORLD_H_
