// Antipodal contacts and two-contact force closure of parallel-jaw grasps
// (reference/graspnet.md §2.3, §4 step 6).
//
// Closing: the jaws start at c ∓ (opening/2)·y, c the fingertip midpoint and y
// the unit closing axis, and each moves towards c (at most opening/2) until
// it touches the surface; the contact is the first front-facing surface hit.
// A jaw that starts inside the material (its first hit is back-facing) or
// reaches c without touching anything gives no contact, and the grasp has no
// force closure (dex-net's close_fingers, with Embree rays instead of an SDF
// march). Contact normals are the hit triangles' geometric normals: exact on
// flat faces, within the facet angle on curved ones (YCB meshes have 16k
// faces); interpolated vertex normals would bend them across sharp edges.
//
// Force closure (Nguyen's two-contact test as dex-net implements it): with
// v = c2 − c1 and contact normals n_i, α_i = arccos(|n_i·v| / |v|); the grasp
// holds at friction µ when max α_i ≤ arctan µ. The required friction is
// therefore µ* = tan(max α_i); a scan over a friction list returns its
// smallest value ≥ µ* (the graspnetAPI scan from 1.2 down to 0.2 gives the
// same), or −1 when none passes.
#ifndef NGF_GRASP_ANTIPODAL_H_
#define NGF_GRASP_ANTIPODAL_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/geometry/ray_caster.h"

namespace ngf::grasp {

// The evaluator's friction coefficients (graspnetAPI fc_list, ascending).
inline constexpr double kEvalFrictionCoefficients[6] = {0.2, 0.4, 0.6, 0.8, 1.0, 1.2};
// The label discretisation {0.1, 0.2, …, 1.0} (graspnetAPI issue #39).
inline constexpr double kLabelFrictionCoefficients[10] = {0.1, 0.2, 0.3, 0.4, 0.5,
                                                          0.6, 0.7, 0.8, 0.9, 1.0};

struct JawContacts {
  bool found = false;  // both jaws touched the surface
  Vec3f point[2];      // contact of the jaw starting at c − (opening/2)y, then c + (opening/2)y
  Vec3f normal[2];     // unit surface normals (outward)
  float width() const { return (point[1] - point[0]).norm(); }
};

// Required friction µ* = tan(max α_i) of two contacts (+inf when a contact
// normal is perpendicular to the contact line, or the contacts coincide).
double RequiredFriction(const JawContacts& contacts);
// Smallest coefficient of `list` (ascending) that is ≥ `required` (with 1e-9
// slack), or −1.
double ScanFriction(double required, absl::Span<const double> list);

// One object's surface for contact queries, in the object's own frame.
// Immutable, thread-safe.
class ContactSurface {
 public:
  // Builds the ray scene and smooth vertex normals of `mesh` (its own normals when it has
  // them). `scene`, when given, must be the ray scene of this very mesh (RayScene::FromMesh,
  // e.g. the one a Scene already holds); it is used instead of building another.
  static absl::StatusOr<std::shared_ptr<const ContactSurface>> Create(
      std::shared_ptr<const TriangleMesh> mesh,
      std::shared_ptr<const geometry::RayScene> scene = nullptr);

  // Closes the jaws for each grasp i (centres, unit closing axes and openings
  // in the object frame). `out` is resized.
  // `smooth_normals`: contact normals interpolated from the vertex normals (NormalAt) instead
  // of the hit triangles' geometric normals (the default, exact on flat faces; smooth normals
  // suit reconstructed meshes, whose facets are noisy).
  void CloseJaws(absl::Span<const Vec3f> centers, absl::Span<const Vec3f> axes,
                 absl::Span<const float> openings, std::vector<JawContacts>* out,
                 bool smooth_normals = false) const;
  JawContacts CloseJaws(const Vec3f& center, const Vec3f& axis, float opening) const;

  const TriangleMesh& mesh() const { return *mesh_; }
  const geometry::RayScene& scene() const { return *scene_; }
  // Interpolated (smooth) unit vertex normal at a hit (primitive, barycentric uv).
  Vec3f NormalAt(uint32_t primitive_id, const Vec2f& uv) const;

 private:
  std::shared_ptr<const TriangleMesh> mesh_;
  std::vector<Vec3f> vertex_normals_;
  std::shared_ptr<const geometry::RayScene> scene_;
};

}  // namespace ngf::grasp

#endif  // NGF_GRASP_ANTIPODAL_H_
