#include "ngf/sim/sim_world.h"

#include <cmath>

#include "ngf/core/status.h"
#include "ngf/geometry/mesh_ops.h"

namespace ngf::sim {
namespace {

// Light wood with a faint 5 cm checker so the table has texture for colour losses.
Vec3f TableAlbedo(const Vec3f& p_W) {
  const int cx = static_cast<int>(std::floor(p_W.x() / 0.05f));
  const int cy = static_cast<int>(std::floor(p_W.y() / 0.05f));
  const float k = ((cx + cy) & 1) ? 0.92f : 1.0f;
  return Vec3f(0.66f, 0.55f, 0.42f) * k;
}

}  // namespace

absl::StatusOr<std::shared_ptr<const SimWorld>> SimWorld::Create(
    std::shared_ptr<const ObjectLibrary> library, const SimScene& scene) {
  auto world = std::shared_ptr<SimWorld>(new SimWorld());
  world->library_ = library;
  world->scene_ = scene;
  world->by_geometry_.assign(library->size() + 1, nullptr);
  world->table_ = std::make_shared<const TriangleMesh>(
      geometry::MakeBox(Vec3f(-kTableHalfSize, -kTableHalfSize, -kTableThickness),
                        Vec3f(kTableHalfSize, kTableHalfSize, 0.0f)));
  NGF_ASSIGN_OR_RETURN(auto table_shape, geometry::MeshShape::Create(world->table_));
  std::vector<geometry::RayScene::Instance> instances;
  instances.push_back({table_shape, SE3::Identity(), 0});
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& so = scene.objects[i];
    auto obj = library->Get(so.object_id);
    if (!obj.ok()) return Annotate(obj.status(), absl::StrCat("scene object ", i));
    if (world->by_geometry_[so.object_id + 1] != nullptr) {
      return InvalidArgument("scene object ", i, ": object id ", so.object_id,
                             " appears twice in the scene");
    }
    world->by_geometry_[so.object_id + 1] = *obj;
    instances.push_back({(*obj)->shape, so.T_W_O, static_cast<uint32_t>(so.object_id + 1)});
  }
  NGF_ASSIGN_OR_RETURN(world->ray_scene_, geometry::RayScene::Build(std::move(instances)));
  return std::shared_ptr<const SimWorld>(world);
}

const LibraryObject* SimWorld::ObjectForGeometry(uint32_t geometry_id) const {
  if (geometry_id == 0 || geometry_id >= by_geometry_.size()) return nullptr;
  return by_geometry_[geometry_id].get();
}

Vec3f SimWorld::Albedo(uint32_t geometry_id, uint32_t primitive_id, const Vec2f& uv,
                       const Vec3f& point_W) const {
  const LibraryObject* obj = ObjectForGeometry(geometry_id);
  if (obj == nullptr) return TableAlbedo(point_W);
  const TriangleMesh& m = *obj->mesh;
  if (!m.has_colors() || primitive_id >= m.faces.size()) return Vec3f(0.6f, 0.6f, 0.6f);
  const Triangle& f = m.faces[primitive_id];
  const float w0 = 1.0f - uv.x() - uv.y();
  Vec3f c = Vec3f::Zero();
  const float w[3] = {w0, uv.x(), uv.y()};
  for (int k = 0; k < 3; ++k) {
    const Rgb8& col = m.colors[f[k]];
    c += w[k] * Vec3f(col.r, col.g, col.b);
  }
  return c / 255.0f;
}

TriangleMesh SimWorld::SceneMesh(bool include_table) const {
  std::vector<TriangleMesh> parts;
  if (include_table) {
    TriangleMesh t = *table_;
    t.colors.clear();
    for (const Vec3f& v : t.vertices) {
      const Vec3f a = TableAlbedo(v) * 255.0f;
      t.colors.push_back(Rgb8{static_cast<uint8_t>(a.x()), static_cast<uint8_t>(a.y()),
                              static_cast<uint8_t>(a.z())});
    }
    parts.push_back(std::move(t));
  }
  for (const SceneObject& so : scene_.objects) {
    const LibraryObject* obj = ObjectForGeometry(so.object_id + 1);
    if (obj == nullptr) continue;
    parts.push_back(geometry::Transformed(*obj->mesh, so.T_W_O));
  }
  std::vector<const TriangleMesh*> ptrs;
  for (const auto& p : parts) ptrs.push_back(&p);
  return geometry::Merge(ptrs);
}

}  // namespace ngf::sim
