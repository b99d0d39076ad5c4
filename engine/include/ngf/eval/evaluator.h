// The GraspNet-1Billion AP evaluator of one frame, following graspnetAPI
// (`GraspNetEval.eval_scene` → `eval_utils.eval_grasp`; reference/graspnet.md
// §4 steps 1–7; DESIGN §6). EvaluateGrasps(scene, grasps_W, config):
//
//  0. Input policy: every grasp is validated (grasp::ValidateGrasp): a
//     non-finite entry, a non-orthonormal or reflected rotation or a negative
//     width is rejected with InvalidArgument naming the row (its index in
//     `grasps_W`) and the field. An empty group is not an error: the result
//     has all precisions 0, AP 0 and zero counts.
//  1. Widths are clipped to [0, max_width_m] (0.1; graspnetAPI clips, it does
//     not reject). The clipped width is the one the gripper check and the
//     force-closure test use and the one GraspRecord reports.
//  2. Pose NMS (grasp::PoseNmsIndices: 0.03 m AND 30°, class-agnostic, score
//     order; equal scores in graspnms's own order, std::sort's, so the same
//     grasps survive as in graspnetAPI).
//  3. Each kept grasp is assigned to the object owning the posed model point
//     nearest to its translation t (column 16, object_id, is ignored; exact
//     search, ties to the lower point index).
//  4. Per-object cap: each object's grasps sorted by score (highest first,
//     stable), the top max_grasps_per_object kept; these are pooled and
//     min_score = the min(top_k, n)-th highest pooled score; per object, the
//     kept grasps with score ≥ min_score are evaluated (so at most
//     max_grasps_per_object per object, about top_k in all; ties at min_score
//     may admit a few more, as in graspnetAPI).
//  5. Collision / empty check (grasp::CheckGripperPoints, graspnetAPI's finger,
//     palm and inner boxes): the scene points are all posed model points plus
//     the table points, cropped per object to the object's model-point bbox ±
//     crop_margin_m (strict inequalities, axis-aligned in the scene's crop
//     frame, see eval_scene.h). A point in a finger or the palm → collided; fewer
//     than grasp::kMinInnerPoints (10) points in the closing region → empty.
//     Either gives µ = −1 (no force-closure test, as graspnetAPI).
//  6. Force closure: the fingertip centre t + depth·approach and the closing
//     axis R[:,1] are taken into the object frame (T_W_O⁻¹) and the jaws
//     closed with opening = width by the configured contact model:
//     ContactModel::kMesh, ContactSurface::CloseJaws (exact contacts on the
//     mesh), or kGraspNet, DexNetSdf::CloseFingers (graspnetAPI's dex-net
//     contacts on the object's SDF). µ = ScanFriction(required friction,
//     friction_coefficients), i.e. the smallest listed coefficient at which
//     the two-contact test passes; −1 when a jaw finds no contact or none
//     passes.
//  7. The evaluated grasps of all objects (object order, each in score order)
//     are sorted by predicted score, highest first (stable). For k = 1..top_k
//     and each listed µ: precision@k = #{i < k : 0 < µ_i ≤ µ} / k; the
//     denominator is k even when fewer than k grasps were evaluated
//     (graspnetAPI issue #20).
// Tied scores after NMS: graspnetAPI orders them in steps 4 and 7 with
// numpy's unstable np.argsort (quicksort; its tie order depends on the numpy
// version and, from numpy 1.26 on AVX-512 CPUs, on the SIMD sort used), so no
// fixed order reproduces it everywhere; ngf keeps ties in NMS order (stable
// sorts). Only files with equal scores are affected.
// AP = mean of the top_k × |µ| table; AP_µ = mean of one column (AP0.4 and
// AP0.8 are columns 1 and 3 of the default list).
//
// Frames and units: grasps and the scene in the world/table frame W, metres.
// (For a graspnetAPI dump in a camera frame, transform the group by T_W_C
// first: GraspGroup::Transformed.) Every step is frame-invariant except the
// crop, whose axes are EvalScene::crop_frame_W().
//
// Thread safety: EvaluateGrasps only reads the scene; concurrent calls on the
// same scene are safe. Uses TBB for the nearest-point search and the gripper
// checks (results do not depend on the thread count).
#ifndef NGF_EVAL_EVALUATOR_H_
#define NGF_EVAL_EVALUATOR_H_

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/eval/eval_scene.h"
#include "ngf/grasp/antipodal.h"
#include "ngf/grasp/grasp.h"
#include "ngf/grasp/nms.h"
#include "ngf/io/json.h"

namespace ngf::eval {

// The contacts of the force-closure test (step 6).
enum class ContactModel {
  kMesh,      // exact: Embree rays on the object mesh (grasp::ContactSurface), ngf's default
  kGraspNet,  // graspnetAPI's: dex-net's march on the SDF (dexnet_contacts.h); objects need sdf
};
const char* ContactModelName(ContactModel model);  // "mesh", "graspnet"
// InvalidArgument naming the value unless "mesh" or "graspnet".
absl::StatusOr<ContactModel> ParseContactModel(const std::string& name);

struct EvalConfig {
  // Grasps kept per object before pooling: 10 in graspnetAPI; the active
  // protocol of the ActiveNGF paper (§4.1) uses 5 (ActiveProtocol()).
  int max_grasps_per_object = 10;
  int top_k = 50;
  // graspnms's thresholds and its tie order (std::sort; see grasp/nms.h).
  grasp::NmsOptions nms = {.tie_order = grasp::TieOrder::kGraspNms};
  double max_width_m = grasp::kMaxGraspWidthM;  // widths are clipped to [0, this]
  double crop_margin_m = 0.05;                  // graspnetAPI `outlier`
  // Ascending; default graspnetAPI's [0.2, 0.4, 0.6, 0.8, 1.0, 1.2].
  std::vector<double> friction_coefficients = std::vector<double>(
      std::begin(grasp::kEvalFrictionCoefficients), std::end(grasp::kEvalFrictionCoefficients));
  ContactModel contacts = ContactModel::kMesh;

  // The graspnetAPI defaults with 5 grasps per object.
  static EvalConfig ActiveProtocol();
  // InvalidArgument naming the field: top_k and max_grasps_per_object ≥ 1,
  // max_width_m > 0, crop_margin_m ≥ 0, NMS thresholds ≥ 0, friction list
  // non-empty, finite, > 0 and strictly ascending.
  absl::Status Validate() const;
};

// One evaluated grasp.
struct GraspRecord {
  grasp::Grasp grasp;      // as evaluated: frame W, width clipped
  size_t input_index = 0;  // row of the grasp in the input group
  int object_index = -1;   // into EvalScene::objects()
  int object_id = -1;      // EvalScene::objects()[object_index].object_id
  bool collided = false;   // a scene point in a finger or the palm
  bool empty = false;      // fewer than 10 scene points in the closing region
  int num_inner_points = 0;
  bool contacts_found = false;  // both jaws touched the object (force-closure test ran)
  // µ* = tan(max contact angle) (+inf when not tested or no contacts).
  double required_friction = std::numeric_limits<double>::infinity();
  // The evaluation score: smallest listed µ at which the grasp holds, or −1
  // (collided, empty, no contacts, or fails at the largest µ).
  double friction = -1.0;
  // True when 0 < friction ≤ mu.
  bool SucceedsAt(double mu) const { return friction > 0 && friction <= mu; }
};

struct EvalCounts {
  size_t input = 0;          // grasps given
  size_t after_nms = 0;      // kept by NMS (all assigned to an object)
  size_t evaluated = 0;      // after the per-object cap / top-k selection
  size_t collided = 0;       // evaluated and collided
  size_t empty = 0;          // evaluated and empty (may also be collided)
  size_t force_closure = 0;  // evaluated with friction > 0 (hold at the largest µ)
};

struct FrameEvaluation {
  int top_k = 50;
  std::vector<double> friction_coefficients;
  // top_k × friction_coefficients.size(), row-major: row k−1 = precision@k.
  std::vector<double> precision;
  double ap = 0;
  std::vector<double> ap_per_mu;  // column means
  // Evaluated grasps sorted by predicted score, highest first.
  std::vector<GraspRecord> grasps;
  EvalCounts counts;

  size_t num_mu() const { return friction_coefficients.size(); }
  // precision@k (1 ≤ k ≤ top_k) at column `mu_index`.
  double Precision(int k, size_t mu_index) const {
    return precision[static_cast<size_t>(k - 1) * num_mu() + mu_index];
  }
  // AP of the column whose coefficient equals `mu` (within 1e-9); NaN if absent.
  double ApAt(double mu) const;
  double ap_04() const { return ApAt(0.4); }
  double ap_08() const { return ApAt(0.8); }
};

// Runs steps 0–7 above. Errors: invalid config or grasp (InvalidArgument);
// grasps given for a scene without objects, or the graspnet contact model on
// a scene whose objects have no SDF (FailedPrecondition).
absl::StatusOr<FrameEvaluation> EvaluateGrasps(const EvalScene& scene,
                                               const grasp::GraspGroup& grasps_W,
                                               const EvalConfig& config = {});

// Precision@k table of already-scored grasps (`friction` per grasp in score
// order, −1 = failure): step 7 alone, exposed for tests.
std::vector<double> PrecisionTable(absl::Span<const double> friction_sorted, int top_k,
                                   absl::Span<const double> friction_coefficients);

// Mean over frames (AP over scenes × frames as graspnetAPI averages).
struct ApSummary {
  size_t num_frames = 0;
  int top_k = 0;
  std::vector<double> friction_coefficients;
  std::vector<double> precision;  // mean table, top_k × |µ|
  double ap = 0;
  std::vector<double> ap_per_mu;
  double ApAt(double mu) const;  // NaN if absent
};
// InvalidArgument when frames differ in top_k or friction list; no frames →
// num_frames 0 and AP 0.
absl::StatusOr<ApSummary> AggregateAp(absl::Span<const FrameEvaluation> frames);

struct EvalJsonOptions {
  bool include_precision = true;  // the top_k × |µ| table
  bool include_grasps = true;     // per-grasp records
  size_t max_grasps = 1000;
  // The frame F the per-grasp R and t are written in, as T_F_W (the records are in W): e.g.
  // the inverse camera pose when the input grasps were in a camera frame. Identity: W.
  SE3 T_out_W;
};
// {"ap", "ap_0.4", "ap_0.8", "ap_per_mu": [...], "friction_coefficients",
//  "top_k", "counts": {...}, "precision": [[...] per k], "grasps": [{"rank",
//  "input_index", "object_index", "object_id", "score", "width", "depth",
//  "height", "R" (row-major 9), "t" (both in options.T_out_W's frame), "collided", "empty",
//  "num_inner_points", "contacts_found", "required_friction" (null when +inf), "friction"}]}
io::Json FrameEvaluationToJson(const FrameEvaluation& eval, const EvalJsonOptions& options = {});
// A few readable lines: AP, AP0.8, AP0.4, counts, precision@{1,10,50} and the
// first `max_grasps` grasps.
std::string FormatEvaluationSummary(const FrameEvaluation& eval, size_t max_grasps = 10);

}  // namespace ngf::eval

#endif  // NGF_EVAL_EVALUATOR_H_
