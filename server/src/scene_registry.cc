#include "ngf/server/scene_registry.h"

#include "absl/strings/str_cat.h"

namespace ngf::server {

absl::StatusOr<std::shared_ptr<SceneEntry>> SceneRegistry::Add(
    std::string id, std::unique_ptr<scene::Scene> scene,
    std::optional<CameraIntrinsics> intrinsics) {
  std::lock_guard<std::mutex> lock(mu_);
  if (static_cast<int>(scenes_.size()) >= max_scenes_) {
    return absl::ResourceExhaustedError(absl::StrCat("the server holds its limit of ", max_scenes_,
                                                     " scenes (--max-scenes); delete one first"));
  }
  if (id.empty()) {
    do {
      id = absl::StrCat("scene-", next_id_++);
    } while (scenes_.count(id) != 0);
  } else if (scenes_.count(id) != 0) {
    return absl::AlreadyExistsError(absl::StrCat("scene_id: scene '", id, "' already exists"));
  }
  auto entry = std::make_shared<SceneEntry>();
  entry->id = id;
  entry->scene = std::move(scene);
  entry->default_intrinsics = intrinsics;
  scenes_.emplace(id, entry);
  return entry;
}

absl::StatusOr<std::shared_ptr<SceneEntry>> SceneRegistry::Get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = scenes_.find(id);
  if (it == scenes_.end()) {
    return absl::NotFoundError(absl::StrCat("scene_id: no scene '", id, "'"));
  }
  return it->second;
}

absl::StatusOr<std::shared_ptr<SceneEntry>> SceneRegistry::Remove(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = scenes_.find(id);
  if (it == scenes_.end()) {
    return absl::NotFoundError(absl::StrCat("scene_id: no scene '", id, "'"));
  }
  std::shared_ptr<SceneEntry> entry = it->second;
  entry->deleted = true;
  scenes_.erase(it);
  return entry;
}

std::vector<std::shared_ptr<SceneEntry>> SceneRegistry::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::shared_ptr<SceneEntry>> out;
  for (const auto& [id, e] : scenes_) out.push_back(e);
  return out;
}

int SceneRegistry::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(scenes_.size());
}

}  // namespace ngf::server
