#include "ngf/eval/detection_score.h"

#include "absl/strings/str_format.h"
#include "ngf/core/status.h"
#include "ngf/eval/evaluator.h"

namespace ngf::eval {
namespace {

absl::StatusOr<ProtocolScore> Score(const EvalScene& scene, const grasp::GraspGroup& grasps_W,
                                    const EvalConfig& config) {
  NGF_ASSIGN_OR_RETURN(const FrameEvaluation e, EvaluateGrasps(scene, grasps_W, config));
  ProtocolScore s;
  s.ap = e.ap;
  s.ap_08 = e.ap_08();
  s.ap_04 = e.ap_04();
  s.evaluated = static_cast<int>(e.counts.evaluated);
  return s;
}

}  // namespace

absl::StatusOr<DetectionScore> ScoreDetection(const EvalScene& scene,
                                              const grasp::GraspGroup& grasps_W,
                                              ContactModel contacts) {
  DetectionScore d;
  d.grasps = static_cast<int>(grasps_W.size());
  EvalConfig graspnet, active = EvalConfig::ActiveProtocol();
  graspnet.contacts = active.contacts = contacts;
  NGF_ASSIGN_OR_RETURN(d.graspnet, Score(scene, grasps_W, graspnet));
  NGF_ASSIGN_OR_RETURN(d.active, Score(scene, grasps_W, active));
  return d;
}

std::string FormatDetectionScore(const DetectionScore& s) {
  return absl::StrFormat(
      "AP %.2f AP0.8 %.2f AP0.4 %.2f (graspnetAPI, %d scored) | AP %.2f AP0.8 %.2f AP0.4 %.2f "
      "(5 per object, %d scored) | %d grasps",
      100 * s.graspnet.ap, 100 * s.graspnet.ap_08, 100 * s.graspnet.ap_04, s.graspnet.evaluated,
      100 * s.active.ap, 100 * s.active.ap_08, 100 * s.active.ap_04, s.active.evaluated, s.grasps);
}

}  // namespace ngf::eval
