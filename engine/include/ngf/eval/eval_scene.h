// The ground truth the GraspNet-1Billion AP evaluator needs for one frame
// (reference/graspnet.md §4, graspnetAPI `GraspNetEval.eval_scene`): the
// objects of the scene posed in the world/table frame W, each with
//   - its mesh and a grasp::ContactSurface (object frame O) for the
//     force-closure test,
//   - its "model points": the mesh vertices voxel-downsampled at 0.008 m
//     (graspnetAPI samples the vertices of models/NNN/nontextured.ply with
//     Open3D's voxel_down_sample), in O and posed in W,
// plus the table points of graspnetAPI's create_table_points.
//
// Frames and units: metres; W = table frame (origin at the table-top centre,
// z up; DESIGN §1). graspnetAPI evaluates in the camera frame of the image;
// every step of the protocol is invariant to that choice except one: the
// per-object crop of the scene points (model bbox ± 0.05 m) is an
// axis-aligned box in the evaluation frame. EvalScene therefore carries a
// "crop frame" E (T_W_E): the camera of the view for scenes read from a
// GraspNet folder (so the crop is exactly graspnetAPI's), W for simulated
// scenes unless EvalSceneOptions::crop_frame_W says otherwise.
//
// Voxel sampling (VoxelDownsample) follows Open3D's VoxelDownSample: the grid
// origin is min(points) − voxel/2, a point p falls in voxel
// floor((p − origin) / voxel), and each occupied voxel yields ONE point, the
// centroid (mean) of the points in it. Output order: voxels in the order their
// first point appears (deterministic; Open3D's order is unspecified).
//
// Table points (CreateTablePoints) follow graspnetAPI's
// create_table_points(lx, ly, lz, dx, dy, dz, grid_size): np.linspace(0, l,
// int(l / grid_size)) on each axis, a full 3-D meshgrid (a solid lattice
// filling the box, not only its surface), shifted by (dx, dy, dz). The
// evaluator uses (1.0, 1.0, 0.05, −0.5, −0.5, −0.05, 0.008): 125 × 125 × 6 =
// 93,750 points spanning x, y ∈ [−0.5, 0.5], z ∈ {−0.05, −0.04, …, 0}.
//
// Thread safety: EvalScene and EvalModel are immutable after construction
// (except set_crop_frame, which must not race with readers); const methods may
// be called concurrently. EvalModelCache is internally synchronised.
#ifndef NGF_EVAL_EVAL_SCENE_H_
#define NGF_EVAL_EVAL_SCENE_H_

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/se3.h"
#include "ngf/core/triangle_mesh.h"
#include "ngf/eval/dexnet_contacts.h"
#include "ngf/geometry/sdf_from_mesh.h"
#include "ngf/grasp/antipodal.h"
#include "ngf/io/graspnet_scene.h"
#include "ngf/sim/object_library.h"
#include "ngf/sim/sim_world.h"

namespace ngf::eval {

// graspnetAPI eval_scene constants.
inline constexpr double kModelVoxelSizeM = 0.008;
inline constexpr double kTableGridSizeM = 0.008;
inline constexpr double kTableSizeXM = 1.0;
inline constexpr double kTableSizeYM = 1.0;
inline constexpr double kTableThicknessM = 0.05;

// Open3D-style voxel down-sampling (see file comment). Non-finite points are
// ignored. voxel_size_m must be > 0 (otherwise the input is returned as is).
std::vector<Vec3d> VoxelDownsample(absl::Span<const Vec3d> points, double voxel_size_m);

// graspnetAPI create_table_points (see file comment); `offset` = (dx, dy, dz).
std::vector<Vec3d> CreateTablePoints(double lx, double ly, double lz, const Vec3d& offset,
                                     double grid_size_m);
// The evaluator's table: CreateTablePoints(1, 1, 0.05, (−0.5, −0.5, −0.05),
// 0.008) in W. Built once, shared.
std::shared_ptr<const std::vector<Vec3d>> DefaultTablePoints();

// Per-mesh evaluation data, in the object frame O. Shared by every scene that
// uses the same mesh.
struct EvalModel {
  std::shared_ptr<const TriangleMesh> mesh;
  std::shared_ptr<const grasp::ContactSurface> surface;
  std::vector<Vec3d> points_O;  // vertices voxel-downsampled at voxel_size_m
  double voxel_size_m = kModelVoxelSizeM;
};

// Builds the contact surface (Embree BVH + vertex normals) and model points of
// `mesh`. Fails on a null mesh, a mesh without faces or an invalid mesh.
absl::StatusOr<std::shared_ptr<const EvalModel>> BuildEvalModel(
    std::shared_ptr<const TriangleMesh> mesh, double voxel_size_m = kModelVoxelSizeM);

// Reuses EvalModels for meshes seen before (key: mesh pointer and voxel size).
// Entries hold the mesh, so a cached pointer is never reused for another mesh.
class EvalModelCache {
 public:
  absl::StatusOr<std::shared_ptr<const EvalModel>> Get(
      const std::shared_ptr<const TriangleMesh>& mesh, double voxel_size_m = kModelVoxelSizeM);
  size_t size() const;
  void Clear();

 private:
  mutable std::mutex mu_;
  std::map<std::pair<const TriangleMesh*, double>, std::shared_ptr<const EvalModel>> models_;
};

// Loads the mesh of a GraspNet / library object id.
using MeshLoader =
    std::function<absl::StatusOr<std::shared_ptr<const TriangleMesh>>(int object_id)>;
// Meshes of an ngf object library (ObjectLibrary::Get(id)->mesh).
MeshLoader LibraryMeshLoader(std::shared_ptr<const sim::ObjectLibrary> library);
// Meshes of a real GraspNet-1Billion root: <root>/models/NNN/nontextured.ply
// (NNN = zero-padded 3-digit id), read once per id and kept (thread-safe).
// Errors name the file.
MeshLoader DatasetMeshLoader(const std::string& root);
// The file DatasetMeshLoader reads for `object_id`.
std::string DatasetModelPath(const std::string& root, int object_id);

// Loads the SDF of an object for the graspnet contact model (dexnet_contacts.h).
using SdfLoader = std::function<absl::StatusOr<std::shared_ptr<const DexNetSdf>>(
    int object_id, const std::shared_ptr<const TriangleMesh>& mesh)>;
// The SDFs of a GraspNet-1Billion root (or an ngf export):
// <root>/models/NNN/textured.sdf, read once per id (thread-safe). Errors name the file.
SdfLoader DatasetSdfLoader(const std::string& root);
std::string DatasetSdfPath(const std::string& root, int object_id);
// SDFs computed from the meshes (geometry::ComputeSdf, SDFGen's grid), once per
// mesh (thread-safe; ~0.3 s per 100³ grid): what an export would write.
SdfLoader ComputedSdfLoader(const geometry::SdfOptions& options = {});

struct EvalSceneOptions {
  double model_voxel_size_m = kModelVoxelSizeM;
  // Table points (graspnetAPI always has them); the evaluator's table is
  // DefaultTablePoints() when true.
  bool include_table = true;
  // Axes of the per-object crop box (see file comment). Unset: the camera of
  // the view for FromGraspNetView, W otherwise.
  std::optional<SE3> crop_frame_W;
  // Shared model cache; nullptr = a cache local to the construction (a mesh
  // used by several objects of the scene is still processed once).
  EvalModelCache* cache = nullptr;
  // When set, every object gets its SDF (EvalObject::sdf) for the graspnet
  // contact model; a loader error fails the construction. Called for the
  // objects in parallel (TBB tasks): it must be thread-safe and must not hold
  // a lock while it runs TBB work (a task waiting for it could deadlock).
  SdfLoader sdf_loader;
};

// One object of the scene.
struct EvalObject {
  int object_id = -1;
  SE3 T_W_O;
  std::shared_ptr<const EvalModel> model;
  std::vector<Vec3d> points_W;           // model->points_O posed by T_W_O
  std::shared_ptr<const DexNetSdf> sdf;  // object frame; null unless an SDF loader was given
  const TriangleMesh& mesh() const { return *model->mesh; }
  const grasp::ContactSurface& surface() const { return *model->surface; }
};

// Input of EvalScene::Create.
struct EvalObjectSpec {
  int object_id = -1;
  SE3 T_W_O;
  std::shared_ptr<const TriangleMesh> mesh;  // in the object frame O
};

class EvalScene {
 public:
  // General constructor. Fails (InvalidArgument naming the object index) on a
  // null/empty mesh or a non-finite / non-rigid pose.
  static absl::StatusOr<EvalScene> Create(const std::vector<EvalObjectSpec>& objects,
                                          const EvalSceneOptions& options = {});
  // The objects of a simulated world with their library meshes.
  static absl::StatusOr<EvalScene> FromSimWorld(const sim::SimWorld& world,
                                                const EvalSceneOptions& options = {});
  // The objects of view `view` of a GraspNet folder: poses T_C_O from the
  // view's annotation XML, T_W_O = T_W_C · T_C_O with T_W_C =
  // cam0_wrt_table · camera_poses[view]; meshes from `loader`. The crop frame
  // defaults to that camera (graspnetAPI), and camera_pose() is set.
  // (graspnetAPI takes the object list from view 0's XML and the poses from
  // each view's; ngf uses the view's XML for both, which lists the same
  // objects in GraspNet and in ngf exports.)
  static absl::StatusOr<EvalScene> FromGraspNetView(const io::GraspNetSceneReader& reader, int view,
                                                    const MeshLoader& loader,
                                                    const EvalSceneOptions& options = {});

  const std::vector<EvalObject>& objects() const { return objects_; }
  size_t num_objects() const { return objects_.size(); }
  // Index of the first object with `object_id`, or −1.
  int FindObject(int object_id) const;

  // Table points in W (empty when the table is off).
  const std::vector<Vec3d>& table_points_W() const { return *table_points_W_; }
  // Every scene point of the collision check, in W: all objects' model points
  // (object 0 first, in object order) followed by the table points.
  const std::vector<Vec3d>& scene_points_W() const { return scene_points_W_; }
  // Number of leading model points in scene_points_W() and their owners.
  size_t num_model_points() const { return point_owner_.size(); }
  const std::vector<int>& point_owner() const { return point_owner_; }
  // The same points in the crop frame E, and each object's model-point
  // bounds in E (the crop box before the margin).
  const std::vector<Vec3d>& scene_points_E() const { return scene_points_E_; }
  const Bounds3d& object_bounds_E(size_t object_index) const { return bounds_E_[object_index]; }

  const SE3& crop_frame_W() const { return T_W_E_; }
  // Changes the crop frame (recomputes scene_points_E and the bounds).
  void set_crop_frame(const SE3& T_W_E);
  // The view's camera pose T_W_C when built from a GraspNet view.
  const std::optional<SE3>& camera_pose() const { return T_W_C_; }

 private:
  void Finish();

  std::vector<EvalObject> objects_;
  std::shared_ptr<const std::vector<Vec3d>> table_points_W_;
  std::vector<Vec3d> scene_points_W_;
  std::vector<int> point_owner_;
  std::vector<Vec3d> scene_points_E_;
  std::vector<Bounds3d> bounds_E_;
  SE3 T_W_E_;
  std::optional<SE3> T_W_C_;
};

}  // namespace ngf::eval

#endif  // NGF_EVAL_EVAL_SCENE_H_
