#include "ngf/grasp/antipodal.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ngf/core/status.h"
#include "ngf/geometry/mesh_ops.h"

namespace ngf::grasp {

double RequiredFriction(const JawContacts& c) {
  const Vec3d v = (c.point[1] - c.point[0]).cast<double>();
  const double len = v.norm();
  if (!c.found || len <= 1e-9) return std::numeric_limits<double>::infinity();
  double max_angle = 0;
  for (int k = 0; k < 2; ++k) {
    const Vec3d n = c.normal[k].cast<double>();
    const double nn = n.norm();
    if (nn <= 1e-12) return std::numeric_limits<double>::infinity();
    const double cosang = std::clamp(std::abs(n.dot(v)) / (nn * len), 0.0, 1.0);
    max_angle = std::max(max_angle, std::acos(cosang));
  }
  if (max_angle >= M_PI / 2 - 1e-12) return std::numeric_limits<double>::infinity();
  return std::tan(max_angle);
}

double ScanFriction(double required, absl::Span<const double> list) {
  for (double mu : list) {
    if (required <= mu + 1e-9) return mu;
  }
  return -1.0;
}

absl::StatusOr<std::shared_ptr<const ContactSurface>> ContactSurface::Create(
    std::shared_ptr<const TriangleMesh> mesh, std::shared_ptr<const geometry::RayScene> scene) {
  if (mesh == nullptr || mesh->faces.empty()) {
    return InvalidArgument("contact surface needs a mesh with faces");
  }
  auto s = std::make_shared<ContactSurface>();
  s->mesh_ = mesh;
  if (mesh->normals.size() == mesh->num_vertices()) {
    s->vertex_normals_ = mesh->normals;
  } else {
    TriangleMesh geometry_only;
    geometry_only.vertices = mesh->vertices;
    geometry_only.faces = mesh->faces;
    geometry::ComputeVertexNormals(&geometry_only);
    s->vertex_normals_ = std::move(geometry_only.normals);  // for NormalAt() callers
  }
  if (scene != nullptr) {
    s->scene_ = std::move(scene);
  } else {
    NGF_ASSIGN_OR_RETURN(s->scene_, geometry::RayScene::FromMesh(mesh));
  }
  return std::shared_ptr<const ContactSurface>(s);
}

Vec3f ContactSurface::NormalAt(uint32_t primitive_id, const Vec2f& uv) const {
  const Triangle& f = mesh_->faces[primitive_id];
  Vec3f n = (1.0f - uv.x() - uv.y()) * vertex_normals_[f[0]] + uv.x() * vertex_normals_[f[1]] +
            uv.y() * vertex_normals_[f[2]];
  const float len = n.norm();
  if (len > 1e-12f) return n / len;
  return geometry::FaceNormal(*mesh_, primitive_id);
}

void ContactSurface::CloseJaws(absl::Span<const Vec3f> centers, absl::Span<const Vec3f> axes,
                               absl::Span<const float> openings, std::vector<JawContacts>* out,
                               bool smooth_normals) const {
  const size_t n = std::min({centers.size(), axes.size(), openings.size()});
  out->assign(n, JawContacts{});
  // Ray 2i: jaw 0 from c − (w/2)y towards +y; ray 2i+1: jaw 1 from c + (w/2)y towards −y.
  // Both rays have unit directions and t_far = w/2 (they stop at the centre).
  std::vector<Vec3f> origins(2 * n), dirs(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const float half = 0.5f * std::max(openings[i], 0.0f);
    origins[2 * i] = centers[i] - half * axes[i];
    dirs[2 * i] = axes[i];
    origins[2 * i + 1] = centers[i] + half * axes[i];
    dirs[2 * i + 1] = -axes[i];
  }
  geometry::RayHits hits;
  scene_->CastRays(origins, dirs, &hits);
  for (size_t i = 0; i < n; ++i) {
    const float half = 0.5f * std::max(openings[i], 0.0f);
    JawContacts& c = (*out)[i];
    bool ok = true;
    for (int k = 0; k < 2 && ok; ++k) {
      const size_t r = 2 * i + k;
      if (!hits.hit(r) || hits.t[r] > half) {
        ok = false;
        break;
      }
      // A back-facing first hit means the jaw started inside the material.
      if (hits.normal[r].dot(dirs[r]) >= 0.0f) {
        ok = false;
        break;
      }
      c.point[k] = origins[r] + hits.t[r] * dirs[r];
      c.normal[k] = smooth_normals ? NormalAt(hits.primitive_id[r], hits.uv[r]) : hits.normal[r];
    }
    c.found = ok;
  }
}

JawContacts ContactSurface::CloseJaws(const Vec3f& center, const Vec3f& axis, float opening) const {
  std::vector<JawContacts> out;
  CloseJaws(absl::MakeConstSpan(&center, 1), absl::MakeConstSpan(&axis, 1),
            absl::MakeConstSpan(&opening, 1), &out);
  return out[0];
}

}  // namespace ngf::grasp
