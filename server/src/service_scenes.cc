// Scene lifecycle calls: CreateScene, GetScene, DeleteScene, SaveScene, LoadScene.
#include <filesystem>

#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/file.h"
#include "service.h"
#include "service_common.h"

namespace ngf::server {

namespace {

absl::StatusOr<scene::SceneConfig> SceneConfigFrom(const v1::CreateSceneRequest& req) {
  scene::SceneConfig c;
  mapping::MapperConfig& m = c.mapper;
  if (req.has_bounds()) {
    NGF_ASSIGN_OR_RETURN(m.field.bounds_W, FromProto(req.bounds(), "create_scene.bounds"));
  }
  const v1::SceneOptions& o = req.options();
  const auto in_range = [](uint64_t v, uint64_t hi, const char* field) -> absl::Status {
    if (v > hi) {
      return absl::InvalidArgumentError(
          absl::StrCat("create_scene.options.", field, ": ", v, " is over ", hi));
    }
    return absl::OkStatus();
  };
  NGF_RETURN_IF_ERROR(in_range(o.iterations_first(), 100000, "iterations_first"));
  NGF_RETURN_IF_ERROR(in_range(o.iterations(), 100000, "iterations"));
  NGF_RETURN_IF_ERROR(in_range(o.rays(), 1000000, "rays"));
  if (o.iterations_first() > 0) m.first_view_iterations = static_cast<int>(o.iterations_first());
  if (o.iterations() > 0) m.iterations_per_phase = static_cast<int>(o.iterations());
  if (o.rays() > 0) m.rays_per_iteration = static_cast<int>(o.rays());
  m.seed = o.seed();
  if (o.mesh_voxel_m() != 0) {
    if (!std::isfinite(o.mesh_voxel_m()) || o.mesh_voxel_m() < 0.001 || o.mesh_voxel_m() > 0.05) {
      return absl::InvalidArgumentError(absl::StrCat(
          "create_scene.options.mesh_voxel_m: ", o.mesh_voxel_m(), " not in [0.001, 0.05]"));
    }
    c.mesh.voxel_size_m = static_cast<float>(o.mesh_voxel_m());
  }
  if (auto s = c.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("create_scene: ", s.message()));
  }
  return c;
}

SceneMeta MetaOf(const SceneEntry& e) {
  return SceneMeta{e.default_intrinsics, e.scene->model() ? e.scene->model()->name() : ""};
}

}  // namespace

absl::StatusOr<std::shared_ptr<const graspness::GraspnessModel>> ModelFor(
    const ServiceState& s, v1::GraspnessSource source) {
  switch (source) {
    case v1::GRASPNESS_SOURCE_UNSPECIFIED:
    case v1::GRASPNESS_ONNX:
      if (s.onnx == nullptr) {
        return absl::FailedPreconditionError(
            absl::StrCat("graspness: the server's ONNX model is not loaded (", s.onnx_error, ")"));
      }
      return s.onnx;
    case v1::GRASPNESS_GEOMETRIC:
      return s.geometric;
    case v1::GRASPNESS_NONE:
      return std::shared_ptr<const graspness::GraspnessModel>();
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("graspness: unknown source ", static_cast<int>(source)));
  }
}

absl::StatusOr<std::shared_ptr<const graspness::GraspnessModel>> ModelNamed(
    const ServiceState& s, const std::string& name) {
  if (name.empty()) return std::shared_ptr<const graspness::GraspnessModel>();
  if (s.geometric != nullptr && name == s.geometric->name()) return s.geometric;
  if (name == "onnx") return ModelFor(s, v1::GRASPNESS_ONNX);
  return absl::FailedPreconditionError(
      absl::StrCat("the saved scene uses graspness model '", name, "', which this server lacks"));
}

void FillSceneInfo(const SceneEntry& e, v1::SceneInfo* info) {
  const scene::Scene& sc = *e.scene;
  info->set_scene_id(e.id);
  info->set_num_views(static_cast<uint32_t>(sc.num_views()));
  const auto mesh = sc.mesh();
  info->set_mesh_vertices(mesh ? static_cast<uint32_t>(mesh->vertices.size()) : 0);
  info->set_mesh_triangles(mesh ? static_cast<uint32_t>(mesh->faces.size()) : 0);
  info->set_memory_bytes(static_cast<uint64_t>(sc.memory().total()));
  ToProto(sc.config().mapper.field.EnlargedBounds(), info->mutable_bounds());
  if (e.default_intrinsics) ToProto(*e.default_intrinsics, info->mutable_intrinsics());
  info->set_graspness_model(sc.model() ? sc.model()->name() : "");
  info->set_version(static_cast<uint64_t>(sc.num_views()));
  info->set_saved_views(e.saved_views.load());
}

v1::SceneInfo RefreshInfo(SceneEntry& e) {
  v1::SceneInfo info;
  FillSceneInfo(e, &info);
  std::lock_guard<std::mutex> lock(e.info_mu);
  e.info = info;
  return info;
}

v1::SceneInfo CachedInfo(SceneEntry& e) {
  v1::SceneInfo info;
  {
    std::lock_guard<std::mutex> lock(e.info_mu);
    info = e.info;
  }
  info.set_saved_views(e.saved_views.load());
  return info;
}

absl::Status NgfService::DoCreateScene(const v1::CreateSceneRequest& req, v1::SceneInfo* rep) {
  if (!req.scene_id().empty()) {
    NGF_RETURN_IF_ERROR(ValidateSceneId(req.scene_id(), "create_scene.scene_id"));
  }
  std::optional<CameraIntrinsics> K;
  if (req.has_intrinsics()) {
    NGF_ASSIGN_OR_RETURN(K, FromProto(req.intrinsics(), "create_scene.intrinsics", s_->limits()));
  }
  NGF_ASSIGN_OR_RETURN(const scene::SceneConfig config, SceneConfigFrom(req));
  if (const uint64_t planes = config.mapper.field.NumPlaneValues() * sizeof(float);
      planes > s_->config.max_plane_bytes()) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "create_scene: the field's planes would take ", planes, " bytes, over the limit of ",
        s_->config.max_plane_bytes(), " (a third of --max-scene-bytes)"));
  }
  NGF_ASSIGN_OR_RETURN(auto model, ModelFor(*s_, req.options().graspness()));
  NGF_ASSIGN_OR_RETURN(std::unique_ptr<scene::Scene> sc, scene::Scene::Create(config, model));
  const int64_t bytes = sc->memory().total();
  if (bytes > s_->config.max_scene_bytes) {
    return absl::ResourceExhaustedError(
        absl::StrCat("create_scene: the empty scene needs ", bytes, " bytes, over the limit of ",
                     s_->config.max_scene_bytes, " per scene (--max-scene-bytes)"));
  }
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Add(req.scene_id(), std::move(sc), K));
  entry->memory_bytes = bytes;
  if (s_->store) {
    if (auto st = s_->store->WriteMeta(entry->id, MetaOf(*entry)); !st.ok()) {
      (void)s_->registry->Remove(entry->id);
      return st;
    }
    s_->store->Request(entry);
  }
  std::shared_lock<std::shared_timed_mutex> lock(entry->mu);
  *rep = RefreshInfo(*entry);
  return absl::OkStatus();
}

absl::Status NgfService::DoGetScene(const std::string& id, v1::SceneInfo* rep) {
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Get(id));
  *rep = CachedInfo(*entry);
  return absl::OkStatus();
}

absl::Status NgfService::DoDeleteScene(const v1::DeleteSceneRequest& req) {
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Remove(req.scene_id()));
  if (s_->store && !req.keep_state()) NGF_RETURN_IF_ERROR(s_->store->Remove(entry->id));
  return absl::OkStatus();
}

absl::Status NgfService::DoSaveScene(grpc::CallbackServerContext* ctx,
                                     const v1::SaveSceneRequest& req, v1::SaveSceneReply* rep) {
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Get(req.scene_id()));
  Timer timer;
  if (!req.return_data()) {
    if (!s_->store) {
      return absl::FailedPreconditionError(
          "save_scene: the server has no --state-dir; ask for return_data instead");
    }
    NGF_RETURN_IF_ERROR(CallAlive(ctx, "before saving"));
    NGF_ASSIGN_OR_RETURN(const uint64_t bytes, s_->store->SaveNow(*entry));
    rep->set_bytes(bytes);
  } else {
    std::shared_lock<std::shared_timed_mutex> lock(entry->mu, std::defer_lock);
    NGF_RETURN_IF_ERROR(LockForCall(ctx, lock, entry->id));
    NGF_ASSIGN_OR_RETURN(std::string bytes, entry->scene->Serialize());
    rep->set_bytes(bytes.size());
    rep->set_data(std::move(bytes));
    rep->set_scene_version(static_cast<uint64_t>(entry->scene->num_views()));
  }
  if (!req.return_data()) rep->set_scene_version(static_cast<uint64_t>(entry->saved_views.load()));
  rep->set_save_ms(timer.ElapsedMs());
  return absl::OkStatus();
}

absl::Status NgfService::DoLoadScene(const v1::LoadSceneRequest& req, v1::SceneInfo* rep) {
  NGF_RETURN_IF_ERROR(ValidateSceneId(req.scene_id(), "load_scene.scene_id"));
  std::unique_ptr<scene::Scene> sc;
  std::optional<CameraIntrinsics> K;
  const auto load = [&](std::shared_ptr<const graspness::GraspnessModel> model) -> absl::Status {
    if (req.source_case() == v1::LoadSceneRequest::kStateFile) {
      if (!s_->store) {
        return absl::FailedPreconditionError(
            "load_scene.state_file: the server has no --state-dir");
      }
      NGF_RETURN_IF_ERROR(ValidateSceneId(req.state_file(), "load_scene.state_file"));
      const std::string path = s_->store->StatePath(req.state_file());
      std::error_code ec;
      if (!std::filesystem::exists(path, ec)) {
        return absl::NotFoundError(
            absl::StrCat("load_scene.state_file: no saved scene '", req.state_file(), "'"));
      }
      NGF_ASSIGN_OR_RETURN(const SceneMeta meta, s_->store->ReadMeta(req.state_file()));
      if (req.graspness() == v1::GRASPNESS_SOURCE_UNSPECIFIED) {
        NGF_ASSIGN_OR_RETURN(model, ModelNamed(*s_, meta.graspness_model));
      }
      NGF_ASSIGN_OR_RETURN(sc, scene::Scene::Load(path, model, s_->config.max_plane_bytes()));
      K = meta.intrinsics;
    } else if (req.source_case() == v1::LoadSceneRequest::kData) {
      auto parsed =
          scene::Scene::Parse(req.data(), "load_scene.data", model, s_->config.max_plane_bytes());
      if (!parsed.ok()) return absl::InvalidArgumentError(parsed.status().message());
      sc = *std::move(parsed);
    } else {
      return absl::InvalidArgumentError("load_scene.source: give state_file or data");
    }
    return absl::OkStatus();
  };
  std::shared_ptr<const graspness::GraspnessModel> model;
  if (req.graspness() != v1::GRASPNESS_SOURCE_UNSPECIFIED ||
      req.source_case() != v1::LoadSceneRequest::kStateFile) {
    NGF_ASSIGN_OR_RETURN(model, ModelFor(*s_, req.graspness()));
  }
  NGF_RETURN_IF_ERROR(load(model));
  const int64_t bytes = sc->memory().total();
  if (bytes > s_->config.max_scene_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat("load_scene: the scene holds ", bytes,
                                                     " bytes, over the limit of ",
                                                     s_->config.max_scene_bytes, " per scene"));
  }
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Add(req.scene_id(), std::move(sc), K));
  entry->memory_bytes = bytes;
  if (s_->store) {
    NGF_RETURN_IF_ERROR(s_->store->WriteMeta(entry->id, MetaOf(*entry)));
    s_->store->Request(entry);
  }
  std::shared_lock<std::shared_timed_mutex> lock(entry->mu);
  *rep = RefreshInfo(*entry);
  return absl::OkStatus();
}

}  // namespace ngf::server
