// The per-scene facade a server or a program holds (DESIGN §2, §3): one
// Neural Graspness Field with its mapper, its keyframes, the graspness model
// that supplies view targets, and the latest mesh with its Embree scene.
//
//   auto scene = Scene::Create(config, model);      // planes + decoders allocated
//   scene->Observe(frame);                           // model → mapping → mesh refresh
//   scene->Render(K, T_W_C);                         // depth, colour, graspness, weights
//   scene->ExportMesh(MeshColoring::kGraspness);     // TSDF zero level with graspness
//   scene->PlanNext(K, candidates);                  // the next best view among candidates
//   scene->Detect();                                 // 6-DoF grasps in the table frame
//   scene->Save(path); Scene::Load(path, model);     // the whole state, bit-exact
//
// Observe(frame) runs, in order: frame validation (on error nothing changes),
// the graspness model on the frame (targets for phase B; no model = no
// graspness training), the mapper (phases A and B, mapping/mapper.h), then the
// mesh refresh (mapping/field_mesh.h) and the build of a new Embree scene,
// swapped in atomically: readers holding the previous ray_scene() snapshot keep
// a valid scene. The new mesh also becomes the mapper's surface guide for rays
// without depth.
//
// Thread safety: Observe, ObserveWithTarget and RefreshMesh mutate the scene
// and must not overlap each other or Render / ExportMesh / Save (one writer;
// a server serialises the calls per scene). ray_scene() and mesh() may be
// called from any thread at any time: they return snapshots that stay valid, and
// so may Detect, which works on such a snapshot.
#ifndef NGF_SCENE_SCENE_H_
#define NGF_SCENE_SCENE_H_

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/grasp/grasp.h"
#include "ngf/grasp/grasp_detector.h"
#include "ngf/graspness/graspness_model.h"
#include "ngf/mapping/field_mesh.h"
#include "ngf/mapping/mapper.h"
#include "ngf/planning/candidates.h"
#include "ngf/planning/information_gain.h"

namespace ngf::scene {

struct SceneConfig {
  mapping::MapperConfig mapper;
  mapping::FieldMeshConfig mesh;
  bool refresh_mesh = true;    // mesh refresh + Embree swap after each Observe
  bool surface_guided = true;  // the mesh guides rays without depth
  // The released ActiveNGF code's variant of Observe: the graspness model runs on the field's
  // rendered surface depth of the view after phase A (at 1/rendered_graspness_downsample of the
  // frame's resolution, upsampled by nearest pixel; 0 where the sensor has no depth) instead of
  // on the sensor depth. Not stored by Save (a policy of the caller, like the model). A model
  // error there does not fail Observe (phase A has run by then): the view trains without a
  // target and SceneObserveStats::mapping.target_error says why.
  bool graspness_on_rendered_depth = false;
  int rendered_graspness_downsample = 2;  // 1–16
  absl::Status Validate() const;
};

struct SceneObserveStats {
  mapping::ObserveStats mapping;
  mapping::FieldMeshStats mesh;
  double graspness_ms = 0;  // graspness model
  double mapping_ms = 0;    // phases A + B
  double mesh_ms = 0;       // marching cubes + cull + vertex attributes
  double embree_ms = 0;     // Embree scene build of the new mesh
  double total_ms = 0;
};

// Bytes held by a scene, by part.
// The scene's own memory. The seeded planes (field/seeded_planes.h) are shared by every scene
// of one configuration and not counted here.
struct SceneMemory {
  int64_t planes = 0, decoders = 0, adam = 0, keyframes = 0, mesh = 0;
  int64_t folded = 0;       // the mapper's folded geometry (Mapper::folded_geometry)
  int64_t encoded_png = 0;  // the keyframes' PNGs kept between snapshots (Serialize)
  int64_t total() const {
    return planes + decoders + adam + keyframes + mesh + folded + encoded_png;
  }
};

namespace internal {
// A scene's PNGs of its keyframes by index, each with the hash of the images it encodes, kept
// between snapshots (shared by the scene and the snapshots taken of it).
struct KeyframePngCache {
  std::mutex mu;
  std::vector<std::pair<uint64_t, std::shared_ptr<const std::string>>> entries;
};
}  // namespace internal

// A scene's state as Scene::Save writes it, captured (Scene::Capture) so that the slow part —
// PNG-encoding the keyframes added since the last snapshot — runs without the scene: capture
// under the scene's reader lock, release it, then Encode. Holds a copy of each keyframe not yet
// encoded. Independent of the scene once captured (it may outlive it). Not thread-safe.
class SceneSnapshot {
 public:
  // The state file's bytes (scene_state.h; what Scene::Parse reads). Encodes the keyframes
  // captured raw and leaves their PNGs in the scene's cache for its next snapshot.
  absl::StatusOr<std::string> Encode() const;
  // How many keyframes Encode has to encode (0: every PNG came from the cache).
  int keyframes_to_encode() const;

 private:
  friend class Scene;
  struct CapturedKeyframe {
    size_t index = 0;
    uint64_t hash = 0;
    std::string header;                      // size, intrinsics, pose, flags
    std::shared_ptr<const std::string> png;  // from the cache, or null: encode `raw`
    std::shared_ptr<const mapping::Keyframe> raw;
  };
  std::string head_;  // magic … keyframe count
  std::vector<CapturedKeyframe> keyframes_;
  std::string tail_;  // the field state and the end marker
  std::shared_ptr<internal::KeyframePngCache> cache_;
};

enum class MeshColoring { kAppearance, kGraspness };

// Next-best-view policies of PlanNext, all scored on the same field and mesh (paper §4.2;
// reference baselines_objects.md). Each gives every candidate a gain; the highest wins.
enum class PlanPolicy {
  // Ours (paper §3.3): each candidate is rendered from the field at 1/downsample (160×90 for
  // the D435 at 8; PlanRender): the field's surface depth d̂ (its TSDF zero crossing, what the
  // mesh shows) and rendered graspness ĝ; the scene's graspness model on d̂ gives
  // the pseudo-graspness g(d̂); the gain is planning::GraspnessInconsistency(d̂, ĝ, g(d̂)).
  kGraspnessInconsistency,
  // A uniform random gain per candidate from `seed` (the random baseline).
  kRandom,
  // Close-loop NBV (Breyer et al.): planning::RearSideGain on the field's TSDF sampled on a
  // close_loop_voxel_m grid over the field's box, voxels observed when a keyframe saw them (at
  // most one truncation behind its depth); rays at 1/downsample.
  kCloseLoop,
  // ACE-NBV-like surrogate (no view-conditioned grasp network exists here): the best grasp
  // score the detector finds on the current mesh with the approach fixed to the candidate's
  // optical axis (template views within 15°), over affordance_points farthest-point graspness
  // seeds (detection.seeds.threshold; every vertex when none reaches it).
  kAffordance,
  // ActiveNeRF's variance reduction (render::VarianceReduction) summed over the candidate's
  // near-surface render and divided by its pixels, with the prior variance of a sample
  // β_min + 1/(1 + n), n = keyframes that observed the point: the closest faithful variant of
  // its learned uncertainty head, which the NGF does not have.
  kActiveNerf,
  // Lee et al.'s uncertainty policy: the mean over rendered pixels of the entropy of the
  // normalised ray weights (render::WeightEntropy) of the near-surface render.
  kWeightEntropy,
};
// "graspness_inconsistency", "random", "close_loop", "affordance", "activenerf",
// "weight_entropy".
const char* PlanPolicyName(PlanPolicy policy);
absl::StatusOr<PlanPolicy> ParsePlanPolicy(const std::string& name);
inline constexpr PlanPolicy kAllPlanPolicies[] = {PlanPolicy::kGraspnessInconsistency,
                                                  PlanPolicy::kRandom,
                                                  PlanPolicy::kCloseLoop,
                                                  PlanPolicy::kAffordance,
                                                  PlanPolicy::kActiveNerf,
                                                  PlanPolicy::kWeightEntropy};

// How PlanNext renders a candidate for the graspness-inconsistency policy.
enum class PlanRender {
  // Mapper::RenderNearSurface: rays cast on the mesh, `front_samples` in front of each hit and
  // `band_samples` around it, graspness head only (the fast path; without a mesh yet, kDense is
  // used).
  kNearSurface,
  // Mapper::Render: the training sampling over the whole ray, colour and graspness heads.
  kFull,
  // Mapper::RenderDense: the released code's mesh-free render, 64 uniform samples then 64 + 8
  // (the dense reference of the fast path).
  kDense,
  // Mapper::RenderSurfaceHits: no volume rendering, the mesh hit refined to the field's zero
  // crossing (2 TSDF samples per ray) and the graspness head there; nothing of the field off
  // the (culled) mesh is seen. A 4.7× faster render than kNearSurface; ranks less like the dense
  // reference (ρ 0.84 / 0.78 against 0.91 / 0.91 in `ngf bench plan`). Without a mesh yet,
  // kDense is used.
  kSurface,
};
const char* PlanRenderName(PlanRender render);  // "near-surface", "full", "dense", "surface"
absl::StatusOr<PlanRender> ParsePlanRender(const std::string& name);

// When PlanNext hints that the robot may stop looking and grasp (paper Fig. 1).
struct StopRule {
  // Stop once Detect finds at least this many grasps scoring ≥ min_grasp_score (0 = never:
  // PlanNext then runs no detection).
  int min_grasps = 0;
  double min_grasp_score = 0.5;
  // Or once the best finite gain is below this (0 = never).
  double min_gain = 0;
  absl::Status Validate() const;
};

struct PlanOptions {
  PlanPolicy policy = PlanPolicy::kGraspnessInconsistency;
  PlanRender render = PlanRender::kNearSurface;
  // kNearSurface samples per ray: around the hit (≥ 2) and in front of it (≥ 0; at most 64 in
  // all). 16 + 12 rank candidates like the dense reference (Spearman ρ ≥ 0.9 in `ngf bench
  // plan`, both on near-tied and on spread candidates); 8 + 8 takes 23 % less planning time at
  // ρ 0.57 / 0.89.
  int band_samples = 16;
  int front_samples = 12;
  planning::GainForm gain_form = planning::GainForm::kBinarizedMean;
  float graspness_threshold = planning::kGraspnessBinaryThreshold;
  int downsample = 8;  // of the intrinsics given to PlanNext, 1–32
  // Ours: the graspness model sees the pseudo-depth with each pixel repeated model_upsample ×
  // model_upsample times (intrinsics scaled) and its output is averaged back per pixel, so a
  // 160×90 render reaches the network at the 320×180 it was trained at; 1 = the render's own
  // resolution (faster; at 160×90 the network then sees objects at half its training scale,
  // which raises the gain of fully observed views from ≈ 0.027 to ≈ 0.047, RESULTS.md). 1–8.
  int model_upsample = 2;
  uint64_t seed = 0;                   // kRandom
  float close_loop_voxel_m = 0.0075f;  // kCloseLoop (active_grasp: 0.3 m / 40)
  int affordance_points = 200;         // kAffordance (ACE-NBV: 200 target points)
  grasp::DetectionConfig detection;    // kAffordance's seeds and the stop rule's Detect
  StopRule stop;
  // Asked before each candidate with the number scored so far (and once before the stop rule's
  // detection): true ends the plan early. The candidates not scored keep a NaN gain, the
  // choice is the best of those scored, the stop rule does not run and PlanResult::interrupted
  // is set. Null = never. A server passes its call's deadline, budget and cancellation here.
  std::function<bool(int scored)> interrupt;
  absl::Status Validate() const;
};

struct ScoredCandidate {
  planning::CandidateView view;
  double gain = 0;  // NaN when the rendered view has no depth (never chosen)
  // The candidate's render (or ray march, or grasp search), and the graspness model on it.
  double render_ms = 0, model_ms = 0;
};

struct PlanResult {
  std::vector<ScoredCandidate> candidates;  // in the input order
  // Index of the chosen candidate: the highest gain, the lowest index on a tie (the released
  // code's strict scan), never a NaN; −1 when there is none.
  int choice = -1;
  // The stop hint of options.stop, and the grasps ≥ min_grasp_score it counted (−1: no
  // detection ran).
  bool stop = false;
  int good_grasps = -1;
  std::string stop_reason;   // "" when stop is false
  bool interrupted = false;  // PlanOptions::interrupt ended the plan early
  int scored = 0;            // candidates scored (all of them unless interrupted)
  // Per stage: the policy's once-per-plan state (close_loop's grid, affordance's detector),
  // the candidates' renders and models, the stop rule's detection, and the whole call.
  double prepare_ms = 0, render_ms = 0, model_ms = 0, detect_ms = 0, total_ms = 0;
  const ScoredCandidate* chosen() const { return choice < 0 ? nullptr : &candidates[choice]; }
};

class Scene {
 public:
  // `model` may be null: views then carry no graspness target.
  static absl::StatusOr<std::unique_ptr<Scene>> Create(
      const SceneConfig& config, std::shared_ptr<const graspness::GraspnessModel> model);

  // Observes one frame; the model predicts its graspness target.
  absl::StatusOr<SceneObserveStats> Observe(const RgbdFrame& frame);
  // Observes one frame with a given graspness target (empty = none), bypassing the model.
  absl::StatusOr<SceneObserveStats> ObserveWithTarget(const RgbdFrame& frame,
                                                      const FloatImage& graspness);

  // Volume-renders the view at 1/downsample of K's resolution (pixel centres
  // preserved). Rays sample around the mesh when there is one.
  absl::StatusOr<mapping::RenderedView> Render(const CameraIntrinsics& K, const SE3& T_W_C,
                                               int downsample = 1) const;

  // Scores `candidates` (camera poses for a camera with intrinsics K, full resolution) with
  // `options.policy` and picks the next view (see PlanPolicy), with the stop hint of
  // options.stop. Zero candidates give an empty result with choice −1. Errors: invalid options
  // or candidates (InvalidArgument naming the candidate); kGraspnessInconsistency without a
  // graspness model, and kAffordance, kActiveNerf or kWeightEntropy before the first mesh
  // (FailedPrecondition).
  // Candidates are rendered one after another, each in parallel over its rays. Const; the same
  // rules as Render (must not overlap Observe).
  absl::StatusOr<PlanResult> PlanNext(const CameraIntrinsics& K,
                                      absl::Span<const planning::CandidateView> candidates,
                                      const PlanOptions& options = {}) const;

  // Re-extracts the mesh from the field now (what Observe does at its end).
  absl::StatusOr<mapping::FieldMeshStats> RefreshMesh();

  // The latest mesh (W, metres; vertex scalar "graspness", appearance colours,
  // normals), or an empty mesh before the first refresh. With kGraspness the
  // colours show the graspness colour map (mapping::GraspnessColor).
  TriangleMesh ExportMesh(MeshColoring coloring = MeshColoring::kGraspness) const;
  // ExportMesh written as binary PLY.
  absl::Status ExportMeshPly(const std::string& path,
                             MeshColoring coloring = MeshColoring::kGraspness) const;

  std::shared_ptr<const TriangleMesh> mesh() const;

  // Grasps on the latest mesh (grasp::DetectGrasps: field graspness ≥ T, farthest-point
  // sampling, synthesis, NMS), in the table frame W, sorted by score. FailedPrecondition
  // before the first mesh; an empty group when no vertex reaches the threshold.
  absl::StatusOr<grasp::GraspGroup> Detect(const grasp::DetectionConfig& config = {},
                                           grasp::DetectionStats* stats = nullptr) const;
  // The Embree scene of the latest mesh (null before the first refresh).
  std::shared_ptr<const geometry::RayScene> ray_scene() const { return ray_scene_.Get(); }

  // Writes the whole state to a versioned binary file (scene_state.h); the
  // mesh is not stored, Load re-extracts it (deterministic).
  absl::Status Save(const std::string& path) const;
  // The bytes Save would write (what Parse reads back): Capture().Encode().
  absl::StatusOr<std::string> Serialize() const;
  // The state captured for Save, e.g. under a reader lock, to be encoded after it is released
  // (SceneSnapshot). Copies the field's stored part and the keyframes whose PNGs are not cached:
  // ≈ 15 ms for four 1280×720 views on the machine of record, ≈ 90 ms more per keyframe for
  // Encode. Safe beside other const calls.
  absl::StatusOr<SceneSnapshot> Capture() const;
  // Reads a file written by Save. The model is not stored (only its name, which
  // must match model->name() when both exist). Errors name the file and what
  // was wrong; nothing is returned on error.
  // Every length and size in the file is checked against the bytes present
  // before anything is allocated for it. The field's planes are not (the
  // texels still at their seeded values are not stored, so a small file may
  // describe a large field): a stored config whose planes take more than
  // `max_plane_bytes` is ResourceExhausted before anything is allocated.
  static constexpr uint64_t kDefaultMaxPlaneBytes = uint64_t{1} << 30;
  static absl::StatusOr<std::unique_ptr<Scene>> Load(
      const std::string& path, std::shared_ptr<const graspness::GraspnessModel> model,
      uint64_t max_plane_bytes = kDefaultMaxPlaneBytes);
  // The same from bytes in memory (a client upload, a fuzzer); `name` stands
  // for the file in errors.
  static absl::StatusOr<std::unique_ptr<Scene>> Parse(
      std::string_view bytes, const std::string& name,
      std::shared_ptr<const graspness::GraspnessModel> model,
      uint64_t max_plane_bytes = kDefaultMaxPlaneBytes);

  const SceneConfig& config() const { return config_; }
  const mapping::Mapper& mapper() const { return *mapper_; }
  mapping::Mapper& mutable_mapper() { return *mapper_; }
  const graspness::GraspnessModel* model() const { return model_.get(); }
  int num_views() const { return static_cast<int>(mapper_->keyframes().size()); }
  SceneMemory memory() const;

 private:
  Scene() = default;
  // The mapper on `frame` (its target `graspness`, or the one `after_geometry` gives after
  // phase A), then the mesh refresh.
  absl::StatusOr<SceneObserveStats> ObserveAndRefresh(
      const RgbdFrame& frame, const FloatImage& graspness,
      const mapping::Mapper::TargetAfterGeometry& after_geometry);
  // SceneConfig::graspness_on_rendered_depth: the model on the field's rendered surface depth.
  absl::StatusOr<FloatImage> PredictOnRenderedDepth(const mapping::Mapper& mapper,
                                                    const RgbdFrame& frame) const;
  // PlanNext's gain of one candidate for the policies that render it (graspness
  // inconsistency, ActiveNeRF, weight entropy); fills the candidate's timings.
  absl::StatusOr<double> RenderedViewGain(const CameraIntrinsics& Kd, const SE3& T_W_C,
                                          const PlanOptions& options, ScoredCandidate* s) const;
  // PlanNext's stop hint (StopRule) on the scored result.
  absl::Status ApplyStopRule(const PlanOptions& options, PlanResult* result) const;
  // Mesh refresh from the current field, then the Embree build and the swap.
  absl::Status ExtractAndSwapMesh(mapping::FieldMeshStats* mesh_stats, double* embree_ms);

  SceneConfig config_;
  std::shared_ptr<const graspness::GraspnessModel> model_;
  std::unique_ptr<mapping::Mapper> mapper_;
  // The keyframes' PNGs between snapshots: a snapshot encodes only the keyframes added (or
  // replaced) since the last one. Its own mutex (Capture runs beside other readers).
  std::shared_ptr<internal::KeyframePngCache> png_cache_ =
      std::make_shared<internal::KeyframePngCache>();
  mutable std::mutex mesh_mu_;
  std::shared_ptr<const TriangleMesh> mesh_;
  geometry::RaySceneHolder ray_scene_;
};

}  // namespace ngf::scene

#endif  // NGF_SCENE_SCENE_H_
