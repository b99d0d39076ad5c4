// The scenes one server holds, by id, with the lock that orders the calls on each.
//
// Locking (the consistency a reader gets): every scene has a reader/writer lock. Observe and
// LoadScene's replacement hold it exclusively; PlanNext, Detect, RenderView, ExportMesh,
// the state snapshot hold it shared; GetScene and ListScenes read the entry's cached info. A reader
// therefore sees the field, the keyframes and the mesh of one and the same Observe — never a field
// trained past the mesh it casts rays on — and concurrent readers of one scene run in parallel.
// Calls on different scenes never wait for each other. The registry's own mutex guards only the id
// → entry map; an entry stays alive while a call holds it, even if the scene is deleted meanwhile.
//
// Thread safety: all methods may be called from any thread.
#ifndef NGF_SERVER_SCENE_REGISTRY_H_
#define NGF_SERVER_SCENE_REGISTRY_H_

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/intrinsics.h"
#include "ngf/scene/scene.h"
#include "ngf/v1/ngf.pb.h"

namespace ngf::server {

struct SceneEntry {
  std::string id;
  std::unique_ptr<scene::Scene> scene;  // guarded by mu (see above)
  std::shared_timed_mutex mu;
  std::optional<CameraIntrinsics> default_intrinsics;  // set at creation
  std::atomic<bool> deleted{false};
  std::atomic<int64_t> saved_views{-1};  // num_views of the last snapshot on disk (−1: none)
  std::atomic<int64_t> memory_bytes{0};  // scene->memory().total() after the last change
  // The scene's info as of its last change, so GetScene and ListScenes answer without waiting
  // for a running Observe (saved_views is filled in when read).
  std::mutex info_mu;
  std::mutex save_mu;  // held by a snapshot or SaveScene from serialising to the rename
  v1::SceneInfo info;  // guarded by info_mu
};

class SceneRegistry {
 public:
  SceneRegistry(int max_scenes) : max_scenes_(max_scenes) {}

  // Adds a scene under `id` ("" = a fresh "scene-<n>"). ALREADY_EXISTS for an id in use,
  // RESOURCE_EXHAUSTED at the scene limit.
  absl::StatusOr<std::shared_ptr<SceneEntry>> Add(std::string id,
                                                  std::unique_ptr<scene::Scene> scene,
                                                  std::optional<CameraIntrinsics> intrinsics);
  // NOT_FOUND naming the id.
  absl::StatusOr<std::shared_ptr<SceneEntry>> Get(const std::string& id) const;
  // Removes the id; the entry is marked deleted. NOT_FOUND naming the id.
  absl::StatusOr<std::shared_ptr<SceneEntry>> Remove(const std::string& id);
  std::vector<std::shared_ptr<SceneEntry>> List() const;  // sorted by id
  int size() const;

 private:
  const int max_scenes_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<SceneEntry>> scenes_;
  int64_t next_id_ = 1;
};

}  // namespace ngf::server

#endif  // NGF_SERVER_SCENE_REGISTRY_H_
