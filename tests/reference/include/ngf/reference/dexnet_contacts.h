// The reference of eval::DexNetSdf: a line-by-line transcription of
// graspnetAPI's dex-net code (meshpy/sdf.py Sdf3D._signed_distance,
// surface_normal, find_zero_crossing_quadratic; grasp.py close_fingers,
// create_line_of_action, find_contact; contacts.py Contact3D._compute_normal;
// quality.py force_closure), keeping its control flow and its numerics
// (numpy.linalg.solve as a pivoted LU, numpy.roots as companion-matrix
// eigenvalues, the normal as the SVD of the centred 3×N point matrix). Slow
// (allocates per call); for tests only.
#ifndef NGF_REFERENCE_DEXNET_CONTACTS_H_
#define NGF_REFERENCE_DEXNET_CONTACTS_H_

#include <optional>

#include "ngf/core/sdf_grid.h"
#include "ngf/core/types.h"

namespace ngf::reference {

struct DexNetContactsReference {
  bool found = false;
  bool jaw_found[2] = {false, false};
  Vec3d point[2] = {Vec3d::Zero(), Vec3d::Zero()};
  Vec3d normal[2] = {Vec3d::Zero(), Vec3d::Zero()};
};

// Sdf3D[coords] (grid coordinates).
double DexNetValueReference(const SdfGrid& grid, const Vec3d& coords);
// Sdf3D.find_zero_crossing_quadratic.
std::optional<Vec3d> DexNetZeroCrossingReference(const Vec3d& x1, double y1, const Vec3d& x2,
                                                 double y2, const Vec3d& x3, double y3);
// ParallelJawPtGrasp3D.close_fingers(check_approach=False) in the object frame.
DexNetContactsReference DexNetCloseFingersReference(const SdfGrid& grid, const Vec3d& center,
                                                    const Vec3d& axis, double width);
// The smallest µ of graspnetAPI's fc_list [1.2 … 0.2] scan at which
// force_closure passes, or −1 (get_grasp_score).
double DexNetGraspScoreReference(const DexNetContactsReference& contacts);

}  // namespace ngf::reference

#endif  // NGF_REFERENCE_DEXNET_CONTACTS_H_
