#include "ngf/server/state_store.h"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <optional>

#include "absl/strings/str_cat.h"
#include "ngf/api/proto_convert.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/file.h"
#include "ngf/io/json.h"
#include "nlohmann/json.hpp"

namespace ngf::server {

using api::FromProto;
using api::ValidateSceneId;

namespace fs = std::filesystem;

constexpr char kStateSuffix[] = ".ngfscene";
constexpr char kMetaSuffix[] = ".meta.json";

absl::StatusOr<std::unique_ptr<StateStore>> StateStore::Open(const std::string& dir, bool log) {
  NGF_RETURN_IF_ERROR(io::EnsureDirectory(dir));
  return std::unique_ptr<StateStore>(new StateStore(dir, log));
}

StateStore::StateStore(std::string dir, bool log) : dir_(std::move(dir)), log_(log) {
  writer_ = std::thread([this] { WriterLoop(); });
}

StateStore::~StateStore() {
  Flush();
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  writer_.join();
}

std::string StateStore::StatePath(const std::string& id) const {
  return (fs::path(dir_) / (id + kStateSuffix)).string();
}
std::string StateStore::MetaPath(const std::string& id) const {
  return (fs::path(dir_) / (id + kMetaSuffix)).string();
}

absl::StatusOr<std::vector<std::string>> StateStore::ListSaved() const {
  std::vector<std::string> ids;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const std::string name = e.path().filename().string();
    const size_t n = sizeof(kStateSuffix) - 1;
    if (name.size() <= n || name.compare(name.size() - n, n, kStateSuffix) != 0) continue;
    const std::string id = name.substr(0, name.size() - n);
    if (ValidateSceneId(id, "state file").ok() && e.is_regular_file()) ids.push_back(id);
  }
  if (ec)
    return absl::NotFoundError(absl::StrCat("cannot list state dir ", dir_, ": ", ec.message()));
  std::sort(ids.begin(), ids.end());
  return ids;
}

absl::Status StateStore::WriteMeta(const std::string& id, const SceneMeta& meta) const {
  nlohmann::json j = nlohmann::json::object();
  j["graspness_model"] = meta.graspness_model;
  if (meta.intrinsics) {
    const CameraIntrinsics& K = *meta.intrinsics;
    j["intrinsics"] = {{"width", K.width}, {"height", K.height}, {"fx", K.fx},
                       {"fy", K.fy},       {"cx", K.cx},         {"cy", K.cy}};
  }
  return io::WriteFileAtomic(MetaPath(id), j.dump(2) + "\n");
}

absl::StatusOr<SceneMeta> StateStore::ReadMeta(const std::string& id) const {
  SceneMeta meta;
  const std::string path = MetaPath(id);
  std::error_code ec;
  if (!fs::exists(path, ec)) return meta;
  NGF_ASSIGN_OR_RETURN(const std::string text, io::ReadFile(path, 1 << 16));
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return DataLoss(path, ": not a JSON object");
  if (j.contains("graspness_model")) {
    if (!j["graspness_model"].is_string()) return DataLoss(path, ": graspness_model: not a string");
    meta.graspness_model = j["graspness_model"].get<std::string>();
  }
  if (j.contains("intrinsics")) {
    const nlohmann::json& k = j["intrinsics"];
    v1::Intrinsics pk;
    try {
      pk.set_width(k.at("width").get<uint32_t>());
      pk.set_height(k.at("height").get<uint32_t>());
      pk.set_fx(k.at("fx").get<double>());
      pk.set_fy(k.at("fy").get<double>());
      pk.set_cx(k.at("cx").get<double>());
      pk.set_cy(k.at("cy").get<double>());
    } catch (const nlohmann::json::exception& e) {
      return DataLoss(path, ": intrinsics: ", e.what());
    }
    NGF_ASSIGN_OR_RETURN(meta.intrinsics, FromProto(pk, absl::StrCat(path, ": intrinsics")));
  }
  return meta;
}

absl::Status StateStore::Remove(const std::string& id) const {
  std::error_code ec;
  fs::remove(StatePath(id), ec);
  fs::remove(MetaPath(id), ec);
  return absl::OkStatus();
}

void StateStore::Request(std::shared_ptr<SceneEntry> entry) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& p : pending_) {
      if (p.get() == entry.get()) return;  // coalesced: the pending snapshot takes the newest
    }
    pending_.push_back(std::move(entry));
  }
  cv_.notify_all();
}

absl::StatusOr<uint64_t> StateStore::SaveNow(SceneEntry& entry) {
  std::lock_guard<std::mutex> save(entry.save_mu);
  Timer timer;
  std::optional<scene::SceneSnapshot> snapshot;
  int64_t views = 0;
  double serialize_ms = 0;  // under the lock: the capture
  {
    std::shared_lock<std::shared_timed_mutex> lock(entry.mu);  // waits for a running Observe
    if (entry.deleted) return uint64_t{0};
    Timer locked;
    NGF_ASSIGN_OR_RETURN(snapshot, entry.scene->Capture());
    views = entry.scene->num_views();
    serialize_ms = locked.ElapsedMs();
  }
  // The new keyframes' PNGs and the assembly, with the scene free again.
  NGF_ASSIGN_OR_RETURN(const std::string bytes, snapshot->Encode());
  snapshot.reset();
  absl::Status st = io::WriteFileAtomic(StatePath(entry.id), bytes);
  // DeleteScene marks the entry, then removes the files: checked after the write, a scene
  // deleted meanwhile never leaves a file behind.
  if (entry.deleted) (void)Remove(entry.id);
  const double ms = timer.ElapsedMs();
  std::lock_guard<std::mutex> lock(mu_);
  if (!st.ok()) {
    ++stats_.errors;
    stats_.last_error = std::string(st.message());
    return st;
  }
  entry.saved_views = views;
  if (log_) {
    std::cerr << absl::StrCat("{\"event\":\"snapshot\",\"scene\":\"", entry.id,
                              "\",\"views\":", views, ",\"bytes\":", bytes.size(),
                              ",\"serialize_ms\":", static_cast<int64_t>(serialize_ms),
                              ",\"total_ms\":", static_cast<int64_t>(ms), "}\n");
  }
  ++stats_.written;
  stats_.total_ms += ms;
  stats_.last_ms = ms;
  stats_.last_serialize_ms = serialize_ms;
  stats_.last_bytes = bytes.size();
  return static_cast<uint64_t>(bytes.size());
}

void StateStore::WriterLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [this] { return stop_ || !pending_.empty(); });
    if (pending_.empty()) return;  // stop_ and nothing left
    std::shared_ptr<SceneEntry> entry = std::move(pending_.front());
    pending_.pop_front();
    ++busy_;
    lock.unlock();
    (void)SaveNow(*entry).status();  // errors are counted in stats_
    lock.lock();
    --busy_;
    cv_.notify_all();
  }
}

void StateStore::Flush() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [this] { return pending_.empty() && busy_ == 0; });
}

SnapshotStats StateStore::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

}  // namespace ngf::server
