// graspnetAPI's contact model: the two jaw contacts and normals of a
// parallel-jaw grasp found on an object's SDF the way dex-net's
// ParallelJawPtGrasp3D.close_fingers finds them (graspnetAPI's force-closure
// evaluation), quirks included. The facts, with file and line references, are
// in docs/DEXNET_EVAL_NOTES.md; the section numbers below are its.
//
//  - Frames (§1c): object frame O (metres) ↔ grid coordinates g (cells):
//    g = (1/dx)·p − (1/dx)·origin and p = dx·g + origin, each input first cast
//    to float32 as autolab_core's point clouds do. Grid coordinates are
//    continuous; node (i, j, k) is at g = (i, j, k).
//  - Value (§1d): trilinear interpolation of the 8 nodes around g clamped to
//    [0, dims − 1]; a corner past the last node counts 0 (its weight is 0).
//    Out of the grid (any g < 0 or ≥ dims) dex-net measures the distance to
//    one of 1000 randomly drawn surface nodes; here it is the distance to the
//    grid box plus the nearest boundary node's |value|, a positive bound. With
//    SDFGen's padding no decision depends on it: points out of the grid are
//    always more than three cells from the surface.
//  - Surface band (§2): |value| < dx·√2/2.
//  - Jaws (§3b): each jaw marches from its tip c ∓ (w/2)·axis to the centre
//    c in max(⌊w/dx⌋, 3) equally spaced samples; the first sample in the band
//    whose quadratic zero-crossing fit succeeds and that is a local minimum of
//    |value| (the next sample is not smaller) is refined to the fit's zero
//    (§3c, §3d: a near-linear fit, |w₀| < 1e-10, is rejected; the root must lie
//    within one cell of the triple's first point). No sign test: a jaw that
//    starts inside the material sees no band sample and finds no contact.
//  - Normals (§4): the unweighted plane fit (smallest principal axis) of the
//    band samples among the contact and 26 points on a 1.5-cell sphere around
//    it; oriented against the jaw's closing direction. A contact whose
//    refined point falls out of the band has no normal and no contact.
//  - Force closure (§5): α_i = arccos(|n_i·d| / |d|) with d the line between
//    the contacts; the grasp holds at µ when max α_i ≤ arctan µ, so the
//    required friction is tan(max α_i). A rounding overshoot |n·d| > |d| makes
//    dex-net's arccos NaN, which passes every test: α = 0 here.
//
// Where this model is wrong and the exact mesh model (grasp::ContactSurface)
// right, see docs/GRASPNET_INTEROP.md: on a flat face the zero-crossing fit is
// near-linear and rejected, so a jaw can march past the true surface and take
// a point inside a thin or hollow part; and the plane fit rounds normals over
// edges and parts thinner than ~3 cells.
//
// Thread safety: immutable after Create; every method is const and may be
// called concurrently.
#ifndef NGF_EVAL_DEXNET_CONTACTS_H_
#define NGF_EVAL_DEXNET_CONTACTS_H_

#include <memory>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/sdf_grid.h"
#include "ngf/core/types.h"

namespace ngf::eval {

// The contacts of one grasp, object frame. Jaw 0 starts at c − (w/2)·axis.
struct SdfJawContacts {
  bool found = false;  // both jaws found a contact with a normal
  bool jaw_found[2] = {false, false};
  Vec3d point[2] = {Vec3d::Zero(), Vec3d::Zero()};
  Vec3d normal[2] = {Vec3d::Zero(), Vec3d::Zero()};  // unit, against the closing direction
};

// dex-net's required friction tan(max α_i) of two contacts; +inf when the
// contacts were not found or coincide, or a normal is perpendicular to the
// contact line.
double DexNetRequiredFriction(const SdfJawContacts& contacts);

// dex-net's find_zero_crossing_quadratic on points x1, x2, x3 (grid
// coordinates) with values y1..y3: the zero of the parabola through them
// along the line, or nullopt (§3d).
std::optional<Vec3d> FindZeroCrossingQuadratic(const Vec3d& x1, double y1, const Vec3d& x2,
                                               double y2, const Vec3d& x3, double y3,
                                               double eps = 1.0);

class DexNetSdf {
 public:
  // Fails (InvalidArgument) when the grid does not validate.
  static absl::StatusOr<std::shared_ptr<const DexNetSdf>> Create(SdfGrid grid);

  const SdfGrid& grid() const { return grid_; }
  double surface_threshold() const { return surface_threshold_; }

  Vec3d ToGrid(const Vec3d& p_O) const;
  Vec3d ToObject(const Vec3d& g) const;
  // The SDF value at grid coordinates g (see the file comment).
  double Value(const Vec3d& g) const;
  bool OnSurface(const Vec3d& g, double* value = nullptr) const;
  // dex-net's surface_normal (delta 1.5 cells) at grid coordinates g, grid
  // frame, pointing towards increasing SDF; nullopt off the band.
  std::optional<Vec3d> SurfaceNormal(const Vec3d& g) const;

  // close_fingers for a grasp with fingertip midpoint `center_O`, unit
  // closing axis `axis_O` and opening `width` (metres, object frame).
  SdfJawContacts CloseFingers(const Vec3d& center_O, const Vec3d& axis_O, double width) const;
  // The same for a batch (TBB over grasps); `out` is resized.
  void CloseFingers(absl::Span<const Vec3d> centers_O, absl::Span<const Vec3d> axes_O,
                    absl::Span<const double> widths, std::vector<SdfJawContacts>* out) const;

 private:
  explicit DexNetSdf(SdfGrid grid);
  // find_contact on a line of grid points; true with the contact (object
  // frame) and its normal when found.
  bool FindContact(const std::vector<Vec3d>& line, Vec3d* point_O, Vec3d* normal_O) const;

  SdfGrid grid_;
  double surface_threshold_ = 0;
  double inv_dx_ = 0;
  Vec3d grid_translation_;  // −(1/dx)·origin
};

}  // namespace ngf::eval

#endif  // NGF_EVAL_DEXNET_CONTACTS_H_
