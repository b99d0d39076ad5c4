// The state directory (--state-dir): one file per scene, written off the RPC path after every
// Observe and read back when a server starts.
//
// Layout: <dir>/<scene_id>.ngfscene is exactly Scene::Save's format (scene/scene_state.h), so
// `ngf detect --load` and any other server read it; <dir>/<scene_id>.meta.json holds what the
// server adds (the scene's default intrinsics and its graspness model's name). Both are written
// atomically (a temporary file in the same folder, fsync, rename), the metadata first, so a crash
// at any moment leaves the previous or the new state, never a torn one. Scene ids are validated
// before they become file names (ValidateSceneId). Several servers may share one directory: a scene
// saved by one can be loaded by another (LoadScene with state_file); two servers writing the same
// id is the operator's mistake (the last rename wins, and the file is still whole).
//
// Snapshots: Request(entry) marks the scene dirty and returns at once; one background thread
// takes the scene's reader lock, serialises it in memory (Scene::Serialize), releases the lock
// and writes the bytes. Requests made while a snapshot is pending coalesce; the file always
// ends at the newest state requested. Flush() waits until nothing is pending.
//
// Thread safety: all methods may be called from any thread.
#ifndef NGF_SERVER_STATE_STORE_H_
#define NGF_SERVER_STATE_STORE_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/server/scene_registry.h"

namespace ngf::server {

struct SnapshotStats {
  uint64_t written = 0, errors = 0;
  double total_ms = 0, last_ms = 0;  // waiting for the scene, serialising, writing
  double last_serialize_ms = 0;      // under the scene's reader lock
  uint64_t last_bytes = 0;
  std::string last_error;
};

struct SceneMeta {
  std::optional<CameraIntrinsics> intrinsics;
  std::string graspness_model;  // the scene's model name ("" = none)
};

class StateStore {
 public:
  // Creates `dir` when missing. Errors name the folder. `log`: one JSON line per snapshot on
  // stderr (scene, views, bytes, serialise and total ms).
  static absl::StatusOr<std::unique_ptr<StateStore>> Open(const std::string& dir, bool log = false);
  ~StateStore();  // flushes, then stops the writer thread

  const std::string& dir() const { return dir_; }
  std::string StatePath(const std::string& id) const;
  std::string MetaPath(const std::string& id) const;

  // Ids with a .ngfscene file, sorted.
  absl::StatusOr<std::vector<std::string>> ListSaved() const;
  absl::Status WriteMeta(const std::string& id, const SceneMeta& meta) const;
  // The metadata of `id` (empty when it has no .meta.json).
  absl::StatusOr<SceneMeta> ReadMeta(const std::string& id) const;
  // Removes both files of `id` (missing files are fine).
  absl::Status Remove(const std::string& id) const;

  // Snapshots `entry` soon (see above).
  void Request(std::shared_ptr<SceneEntry> entry);
  // Serialises `entry` now under its reader lock and writes it; the caller must not hold it.
  // Saves of one scene run one at a time (SceneEntry::save_mu), so the file and saved_views
  // only move forward. Returns the bytes written (0 for a deleted scene).
  absl::StatusOr<uint64_t> SaveNow(SceneEntry& entry);
  void Flush();
  SnapshotStats stats() const;

 private:
  StateStore(std::string dir, bool log);
  void WriterLoop();

  const std::string dir_;
  const bool log_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<SceneEntry>> pending_;
  int busy_ = 0;
  bool stop_ = false;
  SnapshotStats stats_;
  std::thread writer_;
};

}  // namespace ngf::server

#endif  // NGF_SERVER_STATE_STORE_H_
