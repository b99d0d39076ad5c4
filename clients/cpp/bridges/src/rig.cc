#include "ngf/bridges/rig.h"

#include "absl/strings/str_cat.h"

namespace ngf::bridges {
namespace {

absl::Status CheckRigid(const SE3& T, const char* field) {
  auto checked = SE3::FromMatrix(T.matrix());
  if (!checked.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": ", checked.status().message()));
  }
  return absl::OkStatus();
}

}  // namespace

SE3 RigConfig::DefaultGraspTcp() {
  Mat3d R;                    // columns: the TCP's x, y, z in the grasp frame
  R.col(0) = Vec3d(0, 1, 0);  // tool x = closing axis
  R.col(1) = Vec3d(0, 0, 1);  // tool y = height axis
  R.col(2) = Vec3d(1, 0, 0);  // tool z = approach axis
  return SE3(R, Vec3d::Zero());
}

absl::Status RigConfig::Validate() const {
  if (auto s = CheckRigid(T_W_B, "rig.T_W_B"); !s.ok()) return s;
  if (auto s = CheckRigid(T_E_C, "rig.T_E_C"); !s.ok()) return s;
  return CheckRigid(T_G_E, "rig.T_G_E");
}

RigConfig SimulatedRig() {
  RigConfig rig;
  rig.T_W_B = SE3::Translation(Vec3d(0, -0.55, 0));
  rig.T_E_C = SE3::Translation(Vec3d(0, 0.05, 0));
  return rig;
}

SE3 CameraPose(const RigConfig& rig, const SE3& T_B_E) { return rig.T_W_B * T_B_E * rig.T_E_C; }

SE3 TcpPoseForCamera(const RigConfig& rig, const SE3& T_W_C) {
  return rig.T_W_B.inverse() * T_W_C * rig.T_E_C.inverse();
}

GraspMotion PlanGraspMotion(const RigConfig& rig, const SE3& T_W_G, double standoff_m,
                            double lift_m) {
  const SE3 T_B_W = rig.T_W_B.inverse();
  const Vec3d approach_W = T_W_G.R().col(0);
  const SE3 pre_W(T_W_G.R(), T_W_G.t() - standoff_m * approach_W);
  const SE3 lift_W(T_W_G.R(), T_W_G.t() + Vec3d(0, 0, lift_m));
  GraspMotion m;
  m.pre_grasp_B = T_B_W * pre_W * rig.T_G_E;
  m.grasp_B = T_B_W * T_W_G * rig.T_G_E;
  m.lift_B = T_B_W * lift_W * rig.T_G_E;
  return m;
}

}  // namespace ngf::bridges
