#include "ngf/eval/eval_scene.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <unordered_map>
#include <utility>

#include "absl/strings/str_format.h"
#include "ngf/core/status.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/io/ply.h"
#include "ngf/io/sdf_file.h"

namespace ngf::eval {
namespace {

struct VoxelKey {
  int64_t x, y, z;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct VoxelKeyHash {
  size_t operator()(const VoxelKey& k) const {
    uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(k.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(k.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<size_t>(h);
  }
};

// np.linspace(0, length, n): i·length/(n−1), the last value exactly `length`.
std::vector<double> Linspace(double length, int n) {
  std::vector<double> v;
  if (n <= 0) return v;
  if (n == 1) return {0.0};
  const double step = length / (n - 1);
  for (int i = 0; i < n; ++i) v.push_back(i * step);
  v.back() = length;
  return v;
}

absl::Status CheckPose(const SE3& T, size_t index) {
  auto checked = SE3::FromMatrix(T.matrix(), 1e-6);
  if (!checked.ok()) {
    return InvalidArgument("evaluation object ", index,
                           ": pose T_W_O is not rigid: ", checked.status().message());
  }
  return absl::OkStatus();
}

}  // namespace

std::vector<Vec3d> VoxelDownsample(absl::Span<const Vec3d> points, double voxel_size_m) {
  std::vector<Vec3d> finite;
  finite.reserve(points.size());
  for (const Vec3d& p : points) {
    if (p.allFinite()) finite.push_back(p);
  }
  if (!(voxel_size_m > 0) || finite.empty()) return finite;
  Vec3d lo = finite[0];
  for (const Vec3d& p : finite) lo = lo.cwiseMin(p);
  const Vec3d origin = lo - Vec3d::Constant(0.5 * voxel_size_m);
  std::unordered_map<VoxelKey, size_t, VoxelKeyHash> index;
  index.reserve(finite.size());
  std::vector<Vec3d> sum;
  std::vector<int> count;
  for (const Vec3d& p : finite) {
    const Vec3d r = (p - origin) / voxel_size_m;
    const VoxelKey key{static_cast<int64_t>(std::floor(r.x())),
                       static_cast<int64_t>(std::floor(r.y())),
                       static_cast<int64_t>(std::floor(r.z()))};
    auto [it, inserted] = index.try_emplace(key, sum.size());
    if (inserted) {
      sum.push_back(p);
      count.push_back(1);
    } else {
      sum[it->second] += p;
      ++count[it->second];
    }
  }
  for (size_t i = 0; i < sum.size(); ++i) sum[i] /= count[i];
  return sum;
}

std::vector<Vec3d> CreateTablePoints(double lx, double ly, double lz, const Vec3d& offset,
                                     double grid_size_m) {
  std::vector<Vec3d> out;
  if (!(grid_size_m > 0)) return out;
  // Python's int() truncates toward zero.
  const std::vector<double> xs = Linspace(lx, static_cast<int>(lx / grid_size_m));
  const std::vector<double> ys = Linspace(ly, static_cast<int>(ly / grid_size_m));
  const std::vector<double> zs = Linspace(lz, static_cast<int>(lz / grid_size_m));
  out.reserve(xs.size() * ys.size() * zs.size());
  // np.meshgrid(x, y, z, indexing='xy') reshaped to (-1, 3): y outermost, then x, then z.
  for (double y : ys) {
    for (double x : xs) {
      for (double z : zs) out.emplace_back(x + offset.x(), y + offset.y(), z + offset.z());
    }
  }
  return out;
}

std::shared_ptr<const std::vector<Vec3d>> DefaultTablePoints() {
  static const std::shared_ptr<const std::vector<Vec3d>> kTable =
      std::make_shared<const std::vector<Vec3d>>(CreateTablePoints(
          kTableSizeXM, kTableSizeYM, kTableThicknessM,
          Vec3d(-kTableSizeXM / 2, -kTableSizeYM / 2, -kTableThicknessM), kTableGridSizeM));
  return kTable;
}

absl::StatusOr<std::shared_ptr<const EvalModel>> BuildEvalModel(
    std::shared_ptr<const TriangleMesh> mesh, double voxel_size_m) {
  if (mesh == nullptr) return InvalidArgument("evaluation model: null mesh");
  if (mesh->faces.empty() || mesh->vertices.empty()) {
    return InvalidArgument("evaluation model: mesh has ", mesh->vertices.size(), " vertices and ",
                           mesh->faces.size(), " faces (needs both)");
  }
  if (!(voxel_size_m > 0) || !std::isfinite(voxel_size_m)) {
    return InvalidArgument("evaluation model: voxel size must be > 0, got ", voxel_size_m);
  }
  NGF_RETURN_IF_ERROR(Annotate(mesh->Validate(), "evaluation model mesh"));
  auto model = std::make_shared<EvalModel>();
  model->mesh = mesh;
  model->voxel_size_m = voxel_size_m;
  NGF_ASSIGN_OR_RETURN(model->surface, grasp::ContactSurface::Create(mesh));
  std::vector<Vec3d> vertices;
  vertices.reserve(mesh->vertices.size());
  for (const Vec3f& v : mesh->vertices) vertices.push_back(v.cast<double>());
  model->points_O = VoxelDownsample(vertices, voxel_size_m);
  return std::shared_ptr<const EvalModel>(std::move(model));
}

absl::StatusOr<std::shared_ptr<const EvalModel>> EvalModelCache::Get(
    const std::shared_ptr<const TriangleMesh>& mesh, double voxel_size_m) {
  const auto key = std::make_pair(mesh.get(), voxel_size_m);
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = models_.find(key);
    if (it != models_.end()) return it->second;
  }
  // Built outside the lock; a concurrent build of the same mesh keeps the first.
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const EvalModel> model, BuildEvalModel(mesh, voxel_size_m));
  std::lock_guard<std::mutex> lock(mu_);
  auto [it, inserted] = models_.emplace(key, std::move(model));
  return it->second;
}

size_t EvalModelCache::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return models_.size();
}

void EvalModelCache::Clear() {
  std::lock_guard<std::mutex> lock(mu_);
  models_.clear();
}

MeshLoader LibraryMeshLoader(std::shared_ptr<const sim::ObjectLibrary> library) {
  return [library = std::move(library)](
             int object_id) -> absl::StatusOr<std::shared_ptr<const TriangleMesh>> {
    if (library == nullptr) return FailedPrecondition("library mesh loader: no library");
    NGF_ASSIGN_OR_RETURN(std::shared_ptr<const sim::LibraryObject> object, library->Get(object_id));
    return object->mesh;
  };
}

std::string DatasetModelPath(const std::string& root, int object_id) {
  return absl::StrFormat("%s/models/%03d/nontextured.ply", root, object_id);
}

MeshLoader DatasetMeshLoader(const std::string& root) {
  struct State {
    std::mutex mu;
    std::map<int, std::shared_ptr<const TriangleMesh>> meshes;
  };
  auto state = std::make_shared<State>();
  return [root, state](int object_id) -> absl::StatusOr<std::shared_ptr<const TriangleMesh>> {
    if (object_id < 0) return InvalidArgument("dataset mesh loader: object id ", object_id, " < 0");
    {
      std::lock_guard<std::mutex> lock(state->mu);
      auto it = state->meshes.find(object_id);
      if (it != state->meshes.end()) return it->second;
    }
    const std::string path = DatasetModelPath(root, object_id);
    auto mesh = io::ReadPly(path);
    if (!mesh.ok()) return Annotate(mesh.status(), absl::StrCat("object ", object_id, " model"));
    NGF_RETURN_IF_ERROR(Annotate(geometry::CheckObjectMesh(*mesh),
                                 absl::StrCat(path, " (object ", object_id, " model)")));
    auto shared = std::make_shared<const TriangleMesh>(*std::move(mesh));
    std::lock_guard<std::mutex> lock(state->mu);
    return state->meshes.emplace(object_id, std::move(shared)).first->second;
  };
}

std::string DatasetSdfPath(const std::string& root, int object_id) {
  return absl::StrFormat("%s/models/%03d/textured.sdf", root, object_id);
}

SdfLoader DatasetSdfLoader(const std::string& root) {
  struct State {
    std::mutex mu;
    std::map<int, std::shared_ptr<const DexNetSdf>> sdfs;
  };
  auto state = std::make_shared<State>();
  return [root, state](int object_id, const std::shared_ptr<const TriangleMesh>&)
             -> absl::StatusOr<std::shared_ptr<const DexNetSdf>> {
    if (object_id < 0) return InvalidArgument("dataset SDF loader: object id ", object_id, " < 0");
    {
      std::lock_guard<std::mutex> lock(state->mu);
      auto it = state->sdfs.find(object_id);
      if (it != state->sdfs.end()) return it->second;
    }
    const std::string path = DatasetSdfPath(root, object_id);
    auto grid = io::ReadSdf(path);
    if (!grid.ok()) return Annotate(grid.status(), absl::StrCat("object ", object_id, " SDF"));
    NGF_ASSIGN_OR_RETURN(auto sdf, DexNetSdf::Create(*std::move(grid)));
    std::lock_guard<std::mutex> lock(state->mu);
    return state->sdfs.emplace(object_id, std::move(sdf)).first->second;
  };
}

SdfLoader ComputedSdfLoader(const geometry::SdfOptions& options) {
  struct State {
    std::mutex mu;
    // Keyed by mesh; the entry holds the mesh so its address is never reused.
    std::map<const TriangleMesh*,
             std::pair<std::shared_ptr<const TriangleMesh>, std::shared_ptr<const DexNetSdf>>>
        sdfs;
  };
  auto state = std::make_shared<State>();
  return [options, state](int object_id, const std::shared_ptr<const TriangleMesh>& mesh)
             -> absl::StatusOr<std::shared_ptr<const DexNetSdf>> {
    if (mesh == nullptr)
      return InvalidArgument("computed SDF loader: object ", object_id, ": null mesh");
    {
      std::lock_guard<std::mutex> lock(state->mu);
      auto it = state->sdfs.find(mesh.get());
      if (it != state->sdfs.end()) return it->second.second;
    }
    auto grid = geometry::ComputeSdf(*mesh, options);
    if (!grid.ok()) return Annotate(grid.status(), absl::StrCat("object ", object_id, " SDF"));
    NGF_ASSIGN_OR_RETURN(auto sdf, DexNetSdf::Create(*std::move(grid)));
    std::lock_guard<std::mutex> lock(state->mu);
    return state->sdfs.emplace(mesh.get(), std::make_pair(mesh, std::move(sdf)))
        .first->second.second;
  };
}

absl::StatusOr<EvalScene> EvalScene::Create(const std::vector<EvalObjectSpec>& objects,
                                            const EvalSceneOptions& options) {
  EvalModelCache local_cache;
  EvalModelCache* cache = options.cache != nullptr ? options.cache : &local_cache;
  EvalScene scene;
  for (size_t i = 0; i < objects.size(); ++i) {
    const EvalObjectSpec& spec = objects[i];
    NGF_RETURN_IF_ERROR(CheckPose(spec.T_W_O, i));
    if (spec.mesh == nullptr) {
      return InvalidArgument("evaluation object ", i, " (id ", spec.object_id, "): null mesh");
    }
    auto model = cache->Get(spec.mesh, options.model_voxel_size_m);
    if (!model.ok()) {
      return Annotate(model.status(),
                      absl::StrCat("evaluation object ", i, " (id ", spec.object_id, ")"));
    }
    EvalObject o;
    o.object_id = spec.object_id;
    o.T_W_O = spec.T_W_O;
    o.model = *std::move(model);
    o.points_W.reserve(o.model->points_O.size());
    for (const Vec3d& p : o.model->points_O) o.points_W.push_back(spec.T_W_O * p);
    scene.objects_.push_back(std::move(o));
  }
  if (options.sdf_loader) {
    // In parallel: a computed SDF has serial steps that overlap this way. The loaders hold no
    // lock while they compute or read.
    std::vector<absl::Status> status(objects.size());
    tbb::parallel_for(size_t{0}, objects.size(), [&](size_t i) {
      auto sdf = options.sdf_loader(objects[i].object_id, objects[i].mesh);
      if (sdf.ok()) {
        scene.objects_[i].sdf = *std::move(sdf);
      } else {
        status[i] = Annotate(sdf.status(), absl::StrCat("evaluation object ", i, " (id ",
                                                        objects[i].object_id, ")"));
      }
    });
    for (const absl::Status& st : status) NGF_RETURN_IF_ERROR(st);
  }
  scene.table_points_W_ =
      options.include_table ? DefaultTablePoints() : std::make_shared<const std::vector<Vec3d>>();
  scene.T_W_E_ = options.crop_frame_W.value_or(SE3::Identity());
  scene.Finish();
  return scene;
}

absl::StatusOr<EvalScene> EvalScene::FromSimWorld(const sim::SimWorld& world,
                                                  const EvalSceneOptions& options) {
  std::vector<EvalObjectSpec> specs;
  for (const sim::SceneObject& o : world.scene().objects) {
    NGF_ASSIGN_OR_RETURN(std::shared_ptr<const sim::LibraryObject> object,
                         world.library().Get(o.object_id));
    specs.push_back({o.object_id, o.T_W_O, object->mesh});
  }
  return Create(specs, options);
}

absl::StatusOr<EvalScene> EvalScene::FromGraspNetView(const io::GraspNetSceneReader& reader,
                                                      int view, const MeshLoader& loader,
                                                      const EvalSceneOptions& options) {
  const io::GraspNetSceneMeta& meta = reader.meta();
  if (view < 0 || view >= meta.num_views()) {
    return OutOfRange("view ", view, " out of range [0, ", meta.num_views() - 1, "] of scene ",
                      meta.scene_id);
  }
  if (!loader) return InvalidArgument("FromGraspNetView: no mesh loader");
  NGF_ASSIGN_OR_RETURN(std::vector<io::GraspNetObjectPose> poses, reader.ReadAnnotation(view));
  const SE3 T_W_C = meta.T_W_C(view);
  std::vector<EvalObjectSpec> specs;
  for (const io::GraspNetObjectPose& p : poses) {
    auto mesh = loader(p.object_id);
    if (!mesh.ok()) {
      return Annotate(mesh.status(), absl::StrCat("scene ", meta.scene_id, " view ", view,
                                                  " object ", p.object_id));
    }
    specs.push_back({p.object_id, T_W_C * p.T_C_O, *std::move(mesh)});
  }
  EvalSceneOptions opts = options;
  if (!opts.crop_frame_W.has_value()) opts.crop_frame_W = T_W_C;
  NGF_ASSIGN_OR_RETURN(EvalScene scene, Create(specs, opts));
  scene.T_W_C_ = T_W_C;
  return scene;
}

int EvalScene::FindObject(int object_id) const {
  for (size_t i = 0; i < objects_.size(); ++i) {
    if (objects_[i].object_id == object_id) return static_cast<int>(i);
  }
  return -1;
}

void EvalScene::Finish() {
  scene_points_W_.clear();
  point_owner_.clear();
  for (size_t i = 0; i < objects_.size(); ++i) {
    scene_points_W_.insert(scene_points_W_.end(), objects_[i].points_W.begin(),
                           objects_[i].points_W.end());
    point_owner_.insert(point_owner_.end(), objects_[i].points_W.size(), static_cast<int>(i));
  }
  scene_points_W_.insert(scene_points_W_.end(), table_points_W_->begin(), table_points_W_->end());
  set_crop_frame(T_W_E_);
}

void EvalScene::set_crop_frame(const SE3& T_W_E) {
  T_W_E_ = T_W_E;
  const SE3 T_E_W = T_W_E.inverse();
  scene_points_E_.resize(scene_points_W_.size());
  for (size_t i = 0; i < scene_points_W_.size(); ++i)
    scene_points_E_[i] = T_E_W * scene_points_W_[i];
  bounds_E_.assign(objects_.size(), Bounds3d());
  for (size_t i = 0; i < point_owner_.size(); ++i)
    bounds_E_[point_owner_[i]].Extend(scene_points_E_[i]);
}

}  // namespace ngf::eval
