// Ground truth of a simulated scene: grasp labels of its objects, the scene
// collision labels, point / view / pixel graspness (paper Eq. 1, as GSNet
// computes it) and the ground-truth grasps (an oracle detector).
//
//  - point graspness g(p) = share of the 14,400 grasps at label point p with
//    0 < µ ≤ point_mu_max (0.8) and no self- or scene collision;
//  - view graspness of (p, v) = share of the 48 angle × depth grasps with
//    0 < µ ≤ view_mu_max (0.6) and no collision;
//  - pixel graspness of a depth view: every pixel with depth inside the
//    workspace mask (bounding box in W of the object pixels, enlarged by
//    workspace_margin_m = 0.02) takes g of the nearest label point over all
//    objects (no distance limit, as GSNet); other pixels are 0. Raw values
//    and per-frame min–max normalised ones.
// Labels are cached on disk (grasp_labels.h): objects under
// <cache_dir>/objects, scene collision labels under <cache_dir>/scenes.
#ifndef NGF_SIM_GROUND_TRUTH_H_
#define NGF_SIM_GROUND_TRUTH_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/geometry/point_index.h"
#include "ngf/grasp/grasp.h"
#include "ngf/grasp/grasp_labels.h"
#include "ngf/sim/sim_world.h"

namespace ngf::sim {

struct GroundTruthConfig {
  std::string cache_dir;  // required
  grasp::GraspLabelParams label_params;
  double point_mu_max = 0.8;
  double view_mu_max = 0.6;
  double workspace_margin_m = 0.02;
};

// The grasp label cache folder: "$NGF_CACHE_DIR", else "$XDG_CACHE_HOME/ngf", else
// "$HOME/.cache/ngf", else "<the user's home from passwd>/.cache/ngf" (only absolute folders
// count); "" when there is none (the ground truth then refuses to run and says so).
std::string DefaultCacheDir();

// Progress callback: (stage, done, total), stage "object <name>" or "scene collisions".
using GroundTruthProgress = std::function<void(const std::string&, size_t, size_t)>;

// Loads or computes (and caches) one object's labels.
absl::StatusOr<std::shared_ptr<const grasp::ObjectGraspLabels>> ObjectLabels(
    const LibraryObject& object, const GroundTruthConfig& config,
    const GroundTruthProgress& progress = nullptr);

struct PixelGraspness {
  FloatImage raw;         // point graspness of the nearest label point, 0 outside the mask
  FloatImage normalized;  // per-frame min–max over the masked pixels
  LabelImage mask;        // 1 where graspness was assigned
};

class SceneGroundTruth {
 public:
  static absl::StatusOr<std::shared_ptr<const SceneGroundTruth>> Build(
      const SimWorld& world, const GroundTruthConfig& config,
      const GroundTruthProgress& progress = nullptr);

  size_t num_objects() const { return objects_.size(); }
  const grasp::ObjectGraspLabels& labels(size_t i) const { return *objects_[i].labels; }
  const SE3& T_W_O(size_t i) const { return objects_[i].T_W_O; }
  int object_id(size_t i) const { return object_ids_[i]; }
  const grasp::SceneCollisionLabels& collisions() const { return collisions_; }
  // Point graspness of every label point of object i.
  const std::vector<float>& point_graspness(size_t i) const { return point_graspness_[i]; }
  // 300 view graspness values of label point p of object i (not normalised).
  std::vector<float> ViewGraspness(size_t i, size_t p) const;

  // Pixel graspness of a depth view. `frame.label` (object pixels) defines the
  // workspace mask; without labels every valid pixel is masked.
  absl::StatusOr<PixelGraspness> RenderPixelGraspness(const RgbdFrame& frame) const;

  // Feasible grasps (0 < µ ≤ mu_max, collision-free) in W, score 1.1 − µ,
  // height 0.02, object id set; per object at most max_per_object, lowest µ
  // first (ties in a seeded random order).
  grasp::GraspGroup GroundTruthGrasps(double mu_max = 0.8, size_t max_per_object = 200,
                                      uint64_t seed = 0) const;

  // All label points in W with their point graspness (for nearest-point lookups).
  const geometry::PointIndex& label_points_W() const { return *label_index_; }
  float label_graspness(size_t flat_point) const { return all_graspness_[flat_point]; }

 private:
  GroundTruthConfig config_;
  std::vector<grasp::PosedLabels> objects_;
  std::vector<int> object_ids_;
  grasp::SceneCollisionLabels collisions_;
  std::vector<std::vector<float>> point_graspness_;
  std::vector<float> all_graspness_;
  std::unique_ptr<geometry::PointIndex> label_index_;
};

}  // namespace ngf::sim

#endif  // NGF_SIM_GROUND_TRUTH_H_
