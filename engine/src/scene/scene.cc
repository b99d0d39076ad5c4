#include "ngf/scene/scene.h"

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/ply.h"

namespace ngf::scene {

absl::Status SceneConfig::Validate() const {
  if (rendered_graspness_downsample < 1 || rendered_graspness_downsample > 16) {
    return InvalidArgument("SceneConfig.rendered_graspness_downsample=",
                           rendered_graspness_downsample, ": must be in [1, 16]");
  }
  NGF_RETURN_IF_ERROR(mapper.Validate());
  return mesh.Validate();
}

absl::StatusOr<std::unique_ptr<Scene>> Scene::Create(
    const SceneConfig& config, std::shared_ptr<const graspness::GraspnessModel> model) {
  NGF_RETURN_IF_ERROR(config.Validate());
  auto scene = std::unique_ptr<Scene>(new Scene());
  scene->config_ = config;
  scene->model_ = std::move(model);
  NGF_ASSIGN_OR_RETURN(scene->mapper_, mapping::Mapper::Create(config.mapper));
  return scene;
}

absl::StatusOr<SceneObserveStats> Scene::Observe(const RgbdFrame& frame) {
  NGF_RETURN_IF_ERROR(mapper_->CheckFrame(frame, {}));
  const bool predict = model_ != nullptr && config_.mapper.train_graspness;
  if (predict && config_.graspness_on_rendered_depth) {
    NGF_ASSIGN_OR_RETURN(SceneObserveStats stats,
                         ObserveAndRefresh(frame, FloatImage(),
                                           [this](const mapping::Mapper& m, const RgbdFrame& f) {
                                             return PredictOnRenderedDepth(m, f);
                                           }));
    stats.graspness_ms = stats.mapping.target_s * 1e3;  // inside the mapping time
    stats.mapping_ms -= stats.graspness_ms;
    return stats;
  }
  FloatImage target;
  Timer t;
  if (predict) {
    auto predicted = model_->Predict(frame);
    if (!predicted.ok()) {
      return Annotate(predicted.status(), absl::StrCat("graspness model ", model_->name()));
    }
    target = *std::move(predicted);
  }
  const double graspness_ms = t.ElapsedMs();
  NGF_ASSIGN_OR_RETURN(SceneObserveStats stats, ObserveWithTarget(frame, target));
  stats.graspness_ms = graspness_ms;
  stats.total_ms += graspness_ms;
  return stats;
}

absl::StatusOr<FloatImage> Scene::PredictOnRenderedDepth(const mapping::Mapper& mapper,
                                                         const RgbdFrame& frame) const {
  const int f = config_.rendered_graspness_downsample;
  RgbdFrame rendered;
  NGF_ASSIGN_OR_RETURN(rendered.intrinsics, frame.intrinsics.Downsampled(f));
  rendered.T_W_C = frame.T_W_C;
  NGF_ASSIGN_OR_RETURN(mapping::RenderedView view, mapper.Render(rendered.intrinsics, frame.T_W_C));
  rendered.depth_m = std::move(view.surface_depth_m);
  NGF_ASSIGN_OR_RETURN(const FloatImage small, model_->Predict(rendered));
  return ExpandToFrame(small, f, frame);
}

absl::StatusOr<SceneObserveStats> Scene::ObserveWithTarget(const RgbdFrame& frame,
                                                           const FloatImage& graspness) {
  return ObserveAndRefresh(frame, graspness, nullptr);
}

absl::StatusOr<SceneObserveStats> Scene::ObserveAndRefresh(
    const RgbdFrame& frame, const FloatImage& graspness,
    const mapping::Mapper::TargetAfterGeometry& after_geometry) {
  Timer total;
  SceneObserveStats stats;
  NGF_ASSIGN_OR_RETURN(stats.mapping, mapper_->Observe(frame, graspness, after_geometry));
  stats.mapping_ms = stats.mapping.total_s * 1e3;
  if (config_.refresh_mesh) {
    NGF_RETURN_IF_ERROR(ExtractAndSwapMesh(&stats.mesh, &stats.embree_ms));
    stats.mesh_ms = stats.mesh.total_ms;
  }
  stats.total_ms = total.ElapsedMs();
  return stats;
}

absl::Status Scene::ExtractAndSwapMesh(mapping::FieldMeshStats* mesh_stats, double* embree_ms) {
  NGF_ASSIGN_OR_RETURN(TriangleMesh mesh, mapping::ExtractFieldMesh(
                                              mapper_->field(), mapper_->keyframes(), config_.mesh,
                                              mesh_stats, mapper_->folded_geometry()));
  Timer t;
  auto shared = std::make_shared<const TriangleMesh>(std::move(mesh));
  // A field without a zero crossing yet gives an empty mesh: an empty scene
  // (every ray misses) keeps the facade's invariants simple.
  std::shared_ptr<const geometry::RayScene> rs;
  if (shared->num_faces() == 0) {
    NGF_ASSIGN_OR_RETURN(rs, geometry::RayScene::Build({}));
  } else {
    NGF_ASSIGN_OR_RETURN(rs, geometry::RayScene::FromMesh(shared));
  }
  {
    std::lock_guard<std::mutex> lock(mesh_mu_);
    mesh_ = shared;
    ray_scene_.Set(rs);
  }
  mapper_->set_surface_guide(config_.surface_guided ? rs : nullptr);
  *embree_ms = t.ElapsedMs();
  return absl::OkStatus();
}

absl::StatusOr<mapping::FieldMeshStats> Scene::RefreshMesh() {
  mapping::FieldMeshStats st;
  double embree_ms = 0;
  NGF_RETURN_IF_ERROR(ExtractAndSwapMesh(&st, &embree_ms));
  return st;
}

absl::StatusOr<mapping::RenderedView> Scene::Render(const CameraIntrinsics& K, const SE3& T_W_C,
                                                    int downsample) const {
  if (downsample < 1) return InvalidArgument("render downsample must be >= 1, got ", downsample);
  NGF_ASSIGN_OR_RETURN(const CameraIntrinsics Kd, K.Downsampled(downsample));
  return mapper_->Render(Kd, T_W_C);
}

std::shared_ptr<const TriangleMesh> Scene::mesh() const {
  std::lock_guard<std::mutex> lock(mesh_mu_);
  return mesh_;
}

absl::StatusOr<grasp::GraspGroup> Scene::Detect(const grasp::DetectionConfig& config,
                                                grasp::DetectionStats* stats) const {
  std::shared_ptr<const TriangleMesh> m;
  std::shared_ptr<const geometry::RayScene> rays;
  {
    std::lock_guard<std::mutex> lock(mesh_mu_);  // the mesh and its ray scene, swapped together
    m = mesh_;
    rays = ray_scene_.Get();
  }
  if (m == nullptr || m->num_faces() == 0) {
    return absl::FailedPreconditionError(
        "Scene::Detect: the scene has no mesh yet (observe a view first)");
  }
  return grasp::DetectGrasps(std::move(m), config, stats, std::move(rays));
}

TriangleMesh Scene::ExportMesh(MeshColoring coloring) const {
  const std::shared_ptr<const TriangleMesh> m = mesh();
  if (m == nullptr) return TriangleMesh();
  if (coloring == MeshColoring::kGraspness) {
    auto colored = mapping::ColorByGraspness(*m);
    if (colored.ok()) return *std::move(colored);
  }
  return *m;
}

absl::Status Scene::ExportMeshPly(const std::string& path, MeshColoring coloring) const {
  return io::WritePly(path, ExportMesh(coloring));
}

SceneMemory Scene::memory() const {
  SceneMemory m;
  const field::NeuralGraspnessField& f = mapper_->field();
  for (int b = 0; b < field::kNumBranches; ++b) {
    m.planes += static_cast<int64_t>(f.planes(b).num_values() * sizeof(float));
    m.decoders += static_cast<int64_t>(f.decoder(b).num_params() * sizeof(float));
  }
  // Two moments per parameter (an upper bound: untouched plane regions are
  // never committed, see field/sparse_adam.h).
  m.adam = 2 * (m.planes + m.decoders);
  if (const field::FoldedBranch* fg = mapper_->folded_geometry(); fg != nullptr) {
    m.folded = static_cast<int64_t>(fg->bytes());
  }
  for (const mapping::Keyframe& kf : mapper_->keyframes()) {
    m.keyframes += static_cast<int64_t>(kf.bytes());
  }
  {
    std::lock_guard<std::mutex> lock(png_cache_->mu);
    for (const auto& [hash, png] : png_cache_->entries) {
      if (png != nullptr) m.encoded_png += static_cast<int64_t>(png->size());
    }
  }
  if (const auto mesh = this->mesh(); mesh != nullptr) {
    m.mesh = static_cast<int64_t>(mesh->vertices.size() *
                                      (2 * sizeof(Vec3f) + sizeof(Rgb8) + sizeof(float)) +
                                  mesh->faces.size() * sizeof(Triangle));
    // Embree's BVH is roughly the size of the triangle data again.
    m.mesh *= 2;
  }
  return m;
}

}  // namespace ngf::scene
