// The robot–camera rig: the fixed transforms that connect the table frame W, the robot base B,
// the tool centre point E and the wrist camera C, and the poses the active-grasp loop commands.
//
// Conventions (DESIGN §1): T_A_B maps points of frame B into frame A; metres. The camera frame
// is OpenCV's (x right, y down, z forward). A grasp's rotation columns are GraspNet's (x =
// approach, y = closing, z = height) with t the grasp point, in W.
#ifndef NGF_BRIDGES_RIG_H_
#define NGF_BRIDGES_RIG_H_

#include "absl/status/statusor.h"
#include "ngf/core/se3.h"

namespace ngf::bridges {

struct RigConfig {
  SE3 T_W_B;  // the robot base in the table frame
  SE3 T_E_C;  // hand-eye: the camera in the TCP frame
  // The TCP frame that holds a grasp, in the grasp frame G: the default maps the tool's z axis
  // (the usual UR flange convention: z out of the flange) onto the grasp's approach axis x and
  // the tool's x onto the closing axis y, with the TCP at the grasp point.
  SE3 T_G_E = DefaultGraspTcp();
  static SE3 DefaultGraspTcp();
  absl::Status Validate() const;
};

// The simulated rig of `ngf active-grasp` and its tests: the base 0.55 m in front of the table
// centre (−y), the camera 5 cm off the TCP along its y axis, looking along the tool's z.
RigConfig SimulatedRig();

// Where the camera is when the TCP is at T_B_E: T_W_B · T_B_E · T_E_C.
SE3 CameraPose(const RigConfig& rig, const SE3& T_B_E);
// The TCP pose that puts the camera at T_W_C: T_W_B⁻¹ · T_W_C · T_E_C⁻¹.
SE3 TcpPoseForCamera(const RigConfig& rig, const SE3& T_W_C);

// The TCP poses of one grasp execution (grasp pose T_W_G, GraspNet frame, in W): the
// pre-grasp `standoff_m` back along the approach axis, the grasp itself, and the lift
// `lift_m` straight up in W from the grasp.
struct GraspMotion {
  SE3 pre_grasp_B, grasp_B, lift_B;
};
GraspMotion PlanGraspMotion(const RigConfig& rig, const SE3& T_W_G, double standoff_m = 0.10,
                            double lift_m = 0.10);

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_RIG_H_
