// 6-DoF parallel-jaw grasps in the GraspNet-1Billion convention (DESIGN §1,
// reference/graspnet.md §2.1–2.2).
//
// A grasp is expressed in some frame F (the world/table frame W inside the
// engine, the camera frame of one image in GraspNet dump files):
//   - R (3x3 rotation, F ← gripper frame G) has columns x = approach (points from
//     the gripper toward the object), y = closing direction (finger to finger),
//     z = x × y = height direction;
//   - t (metres, in F) is the grasp point; the gripper extends 0.02 m behind it
//     along −x and `depth` ahead of it, so the fingertip midpoint is
//     t + depth·x;
//   - width (m) is the jaw opening, height (m) the finger thickness along z
//     (0.02 in labels; ignored by the evaluator), depth (m) how far the
//     fingertips pass t along x;
//   - score: higher is better; object_id: −1 (or any value) for predictions.
//
// Serialised as the GraspNet 17-float row
//   [score, width, height, depth, R00 R01 R02 R10 R11 R12 R20 R21 R22, tx ty tz, object_id]
// and as (N,17) float64 C-order .npy files (graspnetAPI GraspGroup dumps).
//
// Validation policy (ValidateGraspArray, FromArray, ReadGraspNpy):
//   - rejected, with an error naming the row index and the field:
//       any non-finite entry (NaN or ±inf), a rotation that is not orthonormal
//       (max |RᵀR − I| > 1e-4) or is a reflection (det < 0), width < 0,
//       width, height or depth outside [0, kMaxPlausibleGraspSizeM], a
//       translation beyond ±kMaxGraspTranslationM, an object id that is not an
//       integer in [-1, kMaxGraspObjectId];
//   - accepted: widths in (0.1, 1] m (kMaxGraspWidthM; the evaluator clips them
//       to [0, 0.1], as graspnetAPI does), any finite score, and empty arrays
//       (shape (0,17)).
//
// Thread safety: plain values; const methods may be called concurrently.
#ifndef NGF_GRASP_GRASP_H_
#define NGF_GRASP_GRASP_H_

#include <array>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/se3.h"
#include "ngf/core/types.h"

namespace ngf::grasp {

// Length of one serialised grasp row (graspnetAPI GRASP_ARRAY_LEN).
inline constexpr size_t kGraspRowLen = 17;
// Column offsets inside a row.
inline constexpr size_t kColScore = 0;
inline constexpr size_t kColWidth = 1;
inline constexpr size_t kColHeight = 2;
inline constexpr size_t kColDepth = 3;
inline constexpr size_t kColRotation = 4;      // 9 entries, row-major
inline constexpr size_t kColTranslation = 13;  // 3 entries
inline constexpr size_t kColObjectId = 16;
// Tolerance of the orthonormality check: max |RᵀR − I| entry.
inline constexpr double kRotationOrthoTol = 1e-4;
// Default finger height (m) of GraspNet labels (GRASP_HEIGHT).
inline constexpr double kDefaultGraspHeightM = 0.02;
// Largest jaw opening (m) of the GraspNet gripper (GRASP_MAX_WIDTH); wider
// grasps are accepted and clipped by the evaluator, not rejected.
inline constexpr double kMaxGraspWidthM = 0.10;
// Plausibility limits of the validation policy above.
inline constexpr double kMaxPlausibleGraspSizeM = 1.0;
inline constexpr double kMaxGraspTranslationM = 100.0;
inline constexpr double kMaxGraspObjectId = 1e6;

using GraspRow = std::array<double, kGraspRowLen>;

struct Grasp {
  double score = 0.0;
  double width = 0.0;                    // m
  double height = kDefaultGraspHeightM;  // m
  double depth = 0.0;                    // m
  Mat3d R = Mat3d::Identity();           // F ← G
  Vec3d t = Vec3d::Zero();               // m, in F
  int object_id = -1;

  Vec3d approach() const { return R.col(0); }
  Vec3d closing() const { return R.col(1); }
  Vec3d height_axis() const { return R.col(2); }
  // Midpoint of the fingertips, t + depth·approach (dex-net's grasp centre).
  Vec3d fingertip_center() const { return t + depth * R.col(0); }
  // Pose T_F_G of the gripper frame G (origin at t).
  SE3 pose() const { return SE3(R, t); }

  // Row in the 17-float layout above. object_id is written as a double.
  GraspRow ToRow() const;
  // Unchecked conversion of one 17-entry row (`row.size()` must be 17; other
  // sizes yield a default Grasp). object_id is rounded to the nearest integer;
  // a non-finite or out-of-int-range id becomes −1. Use ValidateGraspRow first
  // for untrusted input.
  static Grasp FromRow(absl::Span<const double> row);

  // This grasp expressed in frame B given T_B_F: R' = T.R·R, t' = T·t.
  Grasp Transformed(const SE3& T_B_F) const;

  friend bool operator==(const Grasp& a, const Grasp& b) {
    return a.score == b.score && a.width == b.width && a.height == b.height && a.depth == b.depth &&
           a.R == b.R && a.t == b.t && a.object_id == b.object_id;
  }
};

// Human-readable name of column `col` of a row: "score", "width", "height",
// "depth", "R(r,c)", "t[i]", "object_id".
std::string GraspColumnName(size_t col);

// One problem found in a grasp array.
struct GraspIssue {
  size_t row = 0;       // row index in the array
  std::string field;    // e.g. "t[1]", "R", "width"
  std::string message;  // full sentence naming the row, field and value
};

// All problems of the rows in `data` (row-major, size must be a multiple of
// 17; otherwise one issue with row 0, field "shape"), at most `max_issues`.
// Per row, non-finite entries are reported per column; the rotation checks run
// only when the 9 rotation entries are finite.
std::vector<GraspIssue> FindGraspIssues(absl::Span<const double> data, size_t max_issues = 1000);
// OK, or InvalidArgument whose message is the first issue's message, followed
// by the total number of bad rows found when more than one.
absl::Status ValidateGraspArray(absl::Span<const double> data);
// Checks one grasp as if it were row `row_index` of an array.
absl::Status ValidateGrasp(const Grasp& grasp, size_t row_index = 0);

// A list of grasps, all in the same frame.
class GraspGroup {
 public:
  GraspGroup() = default;
  explicit GraspGroup(std::vector<Grasp> grasps) : grasps_(std::move(grasps)) {}

  // From `num_rows` × 17 row-major doubles; validated per the policy above.
  static absl::StatusOr<GraspGroup> FromArray(absl::Span<const double> data, size_t num_rows);
  // Row-major (size() × 17) doubles.
  std::vector<double> ToArray() const;

  size_t size() const { return grasps_.size(); }
  bool empty() const { return grasps_.empty(); }
  const Grasp& operator[](size_t i) const { return grasps_[i]; }
  Grasp& operator[](size_t i) { return grasps_[i]; }
  std::vector<Grasp>::const_iterator begin() const { return grasps_.begin(); }
  std::vector<Grasp>::const_iterator end() const { return grasps_.end(); }
  std::vector<Grasp>::iterator begin() { return grasps_.begin(); }
  std::vector<Grasp>::iterator end() { return grasps_.end(); }
  const std::vector<Grasp>& grasps() const { return grasps_; }
  std::vector<Grasp>& mutable_grasps() { return grasps_; }
  void Add(const Grasp& g) { grasps_.push_back(g); }
  void Append(const GraspGroup& other);
  void Clear() { grasps_.clear(); }

  // Sorts by score, highest first; stable (equal scores keep their order);
  // NaN scores go last.
  void SortByScore();
  // Indices of the grasps in SortByScore order (the group is not modified).
  std::vector<size_t> ScoreOrder() const;
  // The grasps at `indices`, in that order (indices must be < size()).
  GraspGroup Subset(absl::Span<const size_t> indices) const;
  // The first min(n, size()) grasps.
  GraspGroup Head(size_t n) const;
  // Re-expresses every grasp in frame B given T_B_F (see Grasp::Transformed).
  void Transform(const SE3& T_B_F);
  GraspGroup Transformed(const SE3& T_B_F) const;
  // Clamps every width to [lo, hi] (the evaluator clips to [0, 0.1]).
  void ClipWidths(double lo, double hi);

  friend bool operator==(const GraspGroup& a, const GraspGroup& b) {
    return a.grasps_ == b.grasps_;
  }

 private:
  std::vector<Grasp> grasps_;
};

// How ReadGraspNpy treats rows the validation policy refuses.
enum class GraspReadMode {
  kStrict,   // any bad row fails the whole file, naming the row and field (the default)
  kLenient,  // first repaired as graspnetAPI reads them (RepairGraspRowLenient), then validated
};

// What lenient reading changed.
struct LenientRepairs {
  size_t skipped_non_finite = 0;     // rows with a NaN or ±inf entry, dropped
  size_t widths_clipped = 0;         // negative widths set to 0 (graspnetAPI clips to [0, 0.1])
  size_t rotations_unreflected = 0;  // det R < 0: z replaced by x × y (graspnetAPI uses only the
                                     // approach and closing columns)
  size_t total() const { return skipped_non_finite + widths_clipped + rotations_unreflected; }
};

// graspnetAPI's reading of one row: false (skip it) when an entry is not finite; otherwise a
// negative width becomes 0 and a reflected rotation gets z = x × y. Other problems (a rotation
// that is not orthonormal, sizes beyond the plausibility limits) are left for validation.
bool RepairGraspRowLenient(GraspRow* row, LenientRepairs* repairs);

// Reads an (N,17) .npy grasp dump (float64 or float32, C order; N may be 0)
// and validates it (policy above; with kLenient after RepairGraspRowLenient, counting the
// repairs in `repairs` when given). Errors name the path and, for bad rows, the row index and
// field.
absl::StatusOr<GraspGroup> ReadGraspNpy(const std::string& path,
                                        GraspReadMode mode = GraspReadMode::kStrict,
                                        LenientRepairs* repairs = nullptr);
// Writes `grasps` as an (N,17) float64 C-order .npy (np.load-compatible,
// graspnetAPI GraspGroup.save_npy layout). Does not validate.
absl::Status WriteGraspNpy(const std::string& path, const GraspGroup& grasps);

}  // namespace ngf::grasp

#endif  // NGF_GRASP_GRASP_H_
