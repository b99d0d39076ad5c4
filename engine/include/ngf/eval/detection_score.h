// Scores one set of detected grasps on a scene with the two protocols of issue 12: graspnetAPI's
// (10 grasps per object, top 50) and the active-perception papers' (5 per object). AP is the
// mean precision over k = 1..50 and µ ∈ {0.2, …, 1.2}; AP0.8 and AP0.4 at one µ (evaluator.h).
#ifndef NGF_EVAL_DETECTION_SCORE_H_
#define NGF_EVAL_DETECTION_SCORE_H_

#include <string>

#include "absl/status/statusor.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/eval/evaluator.h"
#include "ngf/grasp/grasp.h"

namespace ngf::eval {

struct ProtocolScore {
  double ap = 0, ap_08 = 0, ap_04 = 0;  // fractions in [0, 1]
  int evaluated = 0;                    // grasps the protocol scored
};

struct DetectionScore {
  ProtocolScore graspnet;  // EvalConfig{} (10 per object)
  ProtocolScore active;    // EvalConfig::ActiveProtocol() (5 per object)
  int grasps = 0;          // grasps given
};

// The errors of EvaluateGrasps.
// `contacts`: the force-closure contact model (kGraspNet needs the scene's SDFs).
absl::StatusOr<DetectionScore> ScoreDetection(const EvalScene& scene,
                                              const grasp::GraspGroup& grasps_W,
                                              ContactModel contacts = ContactModel::kMesh);

// "AP 41.2 AP0.8 50.1 AP0.4 30.3 | active AP … (N grasps)", percentages.
std::string FormatDetectionScore(const DetectionScore& score);

}  // namespace ngf::eval

#endif  // NGF_EVAL_DETECTION_SCORE_H_
