// The closed loop of a robot with a wrist camera and an ngf-server (DESIGN §3, §7):
//
//   observe → plan → move → observe → … until the stop hint or the step limit
//   → detect → execute the best reachable grasp (pre-grasp standoff_m back along the approach,
//     approach, close, lift) → report.
//
// Frames: the server's scene is in the table frame W; the robot moves its TCP E in its base
// frame B; the rig (bridges/rig.h) holds T_W_B and the hand-eye T_E_C. Candidate views are
// the planning::CapCandidates poses around the workspace centre (the server generates them from
// the current camera pose); a candidate whose TCP pose the robot refuses (out of reach) is
// skipped for the next best. Grasps are tried best first; one whose pre-grasp, grasp or lift
// pose the robot refuses, or that approaches from below the table plane (approach z > 0.2),
// is skipped, up to max_grasp_attempts. Any other device error ends the loop with that error.
//
// Thread safety: RunActiveGrasp uses its devices from the calling thread only.
#ifndef NGF_ACTIVE_GRASP_ACTIVE_GRASP_H_
#define NGF_ACTIVE_GRASP_ACTIVE_GRASP_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/bridges/camera.h"
#include "ngf/bridges/rig.h"
#include "ngf/bridges/robot.h"
#include "ngf/client/client.h"

namespace ngf::active_grasp {

struct ActiveGraspConfig {
  std::string scene_id = "active-grasp";
  // The scene the loop creates (bounds, mapping options); scene_id and intrinsics are set by
  // the loop. The scene is deleted first if it exists and delete_existing is true.
  v1::CreateSceneRequest scene;
  bool delete_existing = true;
  int max_steps = 10;  // next views after the first (the paper's 10)
  v1::Policy policy = v1::POLICY_GRASPNESS_INCONSISTENCY;
  // Candidates: a cap of `candidates` poses around `center_W`, a chord step_m from the camera.
  Vec3d center_W = Vec3d(0, 0, 0.02);
  double step_m = 0.10;
  int candidates = 16;
  double min_elevation_rad = 0.35;  // ≈ 20° above the table
  // The stop hint: enough grasps at or above a score (0 = never; then the step limit).
  int stop_min_grasps = 10;
  double stop_min_grasp_score = 0.5;
  // Execution.
  bool execute = true;
  int max_grasp_attempts = 5;
  double standoff_m = 0.10, lift_m = 0.10;
  bridges::RigConfig rig;
  bridges::MoveOptions move;
  absl::Status Validate() const;
};

struct ActiveGraspStep {
  int step = 0;                // 0 = the start view
  SE3 T_W_C;                   // where the frame was taken
  double observe_ms = 0;       // the Observe call (server side: mapping + mesh)
  double plan_ms = 0;          // the PlanNext call (0 on the last step)
  double move_ms = 0;          // the robot's motion to the next view
  double gain = 0;             // of the chosen next view
  bool stop = false;           // the stop hint after this view
  int good_grasps = -1;        // counted by the stop rule
  int skipped_candidates = 0;  // refused by the robot
};

struct ActiveGraspReport {
  std::vector<ActiveGraspStep> steps;
  std::string stop_reason;        // "stop hint: …", "step limit"
  std::vector<v1::Grasp> grasps;  // Detect's, best first (table frame)
  int executed = -1;              // index into grasps of the executed grasp; −1: none
  int skipped_grasps = 0;         // unreachable or from below
  double detect_ms = 0, execute_ms = 0, total_ms = 0;
  std::string outcome;  // "executed", "no reachable grasp", "no grasp", "not executed"
};

absl::StatusOr<ActiveGraspReport> RunActiveGrasp(client::NgfClient& server, bridges::Camera& camera,
                                                 bridges::Robot& robot,
                                                 const ActiveGraspConfig& config);

// The report as JSON (what `ngf active-grasp --out` writes).
std::string ReportJson(const ActiveGraspReport& report);

}  // namespace ngf::active_grasp

#endif  // NGF_ACTIVE_GRASP_ACTIVE_GRASP_H_
