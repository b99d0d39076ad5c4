// Quality of a mapped field against the simulator's ground truth (issue 4's
// quality figures): rendered depth and graspness on observed views, and mesh
// accuracy / completion against the ground-truth scene surface.
#ifndef NGF_EVAL_MAPPING_QUALITY_H_
#define NGF_EVAL_MAPPING_QUALITY_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/image.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/random.h"
#include "ngf/core/se3.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/mapping/mapper.h"

namespace ngf::eval {

// Sums over the pixels of one or more views; Add() merges.
struct ViewQuality {
  int64_t object_pixels = 0;
  double depth_abs_sum_m = 0;     // Σ |rendered − true| depth on object pixels
  double depth_signed_sum_m = 0;  // Σ (rendered − true): < 0 is towards the camera
  double surface_abs_sum_m = 0;   // Σ |TSDF zero crossing − true| depth on object pixels
  // Interior object pixels: all 8 neighbours are object pixels within 1 cm of
  // its true depth (no silhouette, where rendered depth mixes two surfaces).
  int64_t interior_pixels = 0;
  double interior_abs_sum_m = 0;          // Σ |rendered − true| on interior pixels
  double interior_signed_sum_m = 0;       // Σ (rendered − true) on interior pixels
  double interior_surface_abs_sum_m = 0;  // Σ |zero crossing − true| on interior pixels
  int64_t grasp_pixels = 0;               // pixels with a graspness target (true depth > 0)
  double grasp_abs_sum = 0;               // Σ |rendered − target| graspness
  std::vector<float> targets;             // the targets, for the constant baseline
  void Add(const ViewQuality& o);
  double depth_l1_m() const { return object_pixels ? depth_abs_sum_m / object_pixels : 0; }
  double interior_l1_m() const {
    return interior_pixels ? interior_abs_sum_m / interior_pixels : 0;
  }
  double surface_l1_m() const { return object_pixels ? surface_abs_sum_m / object_pixels : 0; }
  // Mean signed error (bias) of the rendered depth; negative = too near.
  double depth_bias_m() const { return object_pixels ? depth_signed_sum_m / object_pixels : 0; }
  double interior_bias_m() const {
    return interior_pixels ? interior_signed_sum_m / interior_pixels : 0;
  }
  double interior_surface_l1_m() const {
    return interior_pixels ? interior_surface_abs_sum_m / interior_pixels : 0;
  }
  double graspness_mae() const { return grasp_pixels ? grasp_abs_sum / grasp_pixels : 0; }
  // MAE of the best constant predictor (the median target).
  double constant_mae() const;
};

// Compares a rendered view with the true (noise-free) frame of the same camera:
// object pixels are truth.label > 0 with truth depth > 0. `target` (may be
// empty) is the true per-pixel graspness, compared where the truth has depth.
absl::StatusOr<ViewQuality> CompareView(const mapping::RenderedView& rendered,
                                        const RgbdFrame& truth, const FloatImage& target);

struct MeshQuality {
  double accuracy_mean_m = 0;    // mesh surface samples → nearest true surface
  double completion_mean_m = 0;  // true object surface samples → nearest mesh point
  double accuracy_ratio_5mm = 0, completion_ratio_5mm = 0;  // fraction within 5 mm
  int64_t samples = 0;
  // Completion over the true object surface that some observing camera saw
  // (in its image, facing it, unoccluded in the true scene): what mapping can
  // be asked to complete. Zero with no cameras.
  double visible_completion_mean_m = 0, visible_completion_ratio_5mm = 0;
  int64_t visible_samples = 0;  // of the `samples` completion samples
  // Accuracy over the reconstructed surface some camera sees (same test, the
  // reconstruction occluding itself): the part a renderer or planner shows.
  double visible_accuracy_mean_m = 0, visible_accuracy_ratio_5mm = 0;
  int64_t visible_accuracy_samples = 0;  // of the `samples` accuracy samples
  // Completion over the true object surface that does not rest on the table
  // (OnTable): an object's bottom face pressed onto the table top is no
  // surface of the scene, so no reconstruction has it; the rest is what a
  // complete reconstruction would show.
  double free_completion_mean_m = 0, free_completion_ratio_5mm = 0;
  int64_t free_samples = 0;  // of the `samples` completion samples
};

// A camera that observed the scene: intrinsics and pose T_W_C (z forward).
struct ObservingCamera {
  CameraIntrinsics intrinsics;
  SE3 T_W_C;
};

// `truth` is the full true scene (objects and table) for accuracy;
// `truth_objects` the object surfaces sampled for completion. `n` samples per
// side. `cameras` (may be empty) give the visible completion. InvalidArgument
// if a mesh is empty.
absl::StatusOr<MeshQuality> CompareMeshes(const TriangleMesh& mesh, const geometry::RayScene& truth,
                                          const TriangleMesh& truth_objects, size_t n, Rng* rng,
                                          absl::Span<const ObservingCamera> cameras = {});

// Which `points` (with outward unit `normals`) some camera sees: inside its
// image, facing it, and with nothing of `scene` between point and camera.
std::vector<bool> VisibleFromCameras(absl::Span<const Vec3f> points,
                                     absl::Span<const Vec3f> normals,
                                     const geometry::RayScene& scene,
                                     absl::Span<const ObservingCamera> cameras);

// Which `points` (with outward unit `normals`) rest on the table top, the
// plane z = table_top_z of W (0 for the simulator's table): within gap_m of
// it, facing down (normal z < −0.5). Points without a normal (normals shorter
// than points) count as not on the table.
std::vector<bool> OnTable(absl::Span<const Vec3f> points, absl::Span<const Vec3f> normals,
                          float table_top_z = 0.0f, float gap_m = 0.001f);

}  // namespace ngf::eval

#endif  // NGF_EVAL_MAPPING_QUALITY_H_
