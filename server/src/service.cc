// The handlers: auth, dispatch to the work pool, statistics and the request log.
#include "service.h"

#include <ctime>
#include <iostream>
#include <mutex>

#include "absl/strings/str_format.h"
#include "ngf/core/status.h"
#include "nlohmann/json.hpp"
#include "service_common.h"

namespace ngf::server {
namespace {

std::mutex log_mu;

// Equal in time independent of where the strings differ.
bool ConstantTimeEquals(absl::string_view a, absl::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

std::string NowIso() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const int ms = static_cast<int>(
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  return absl::StrFormat("%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                         tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
}

template <typename Req>
std::string SceneOf(const Req* req) {
  if constexpr (requires { req->scene_id(); }) {
    return req->scene_id();
  } else {
    return "";
  }
}

}  // namespace

absl::Status NgfService::Authorize(grpc::CallbackServerContext* ctx) const {
  if (s_->config.token.empty()) return absl::OkStatus();
  const auto& md = ctx->client_metadata();
  auto it = md.find("authorization");
  if (it == md.end()) {
    return absl::UnauthenticatedError("missing 'authorization: Bearer <token>' metadata");
  }
  const absl::string_view value(it->second.data(), it->second.size());
  constexpr absl::string_view kBearer = "Bearer ";
  if (value.substr(0, kBearer.size()) != kBearer ||
      !ConstantTimeEquals(value.substr(kBearer.size()), s_->config.token)) {
    return absl::UnauthenticatedError("authorization: wrong bearer token");
  }
  return absl::OkStatus();
}

void NgfService::Record(const char* method, const std::string& scene,
                        std::chrono::steady_clock::time_point start, const absl::Status& status) {
  const double ms = MsSince(start);
  s_->stats.Record(method, ms, status.ok());
  if (!s_->config.log_requests) return;
  nlohmann::json j = {{"ts", NowIso()},
                      {"rpc", method},
                      {"code", absl::StatusCodeToString(status.code())},
                      {"ms", std::round(ms * 100) / 100}};
  if (!scene.empty()) j["scene"] = scene;
  if (!status.ok()) j["error"] = std::string(status.message());
  const std::string line = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::lock_guard<std::mutex> lock(log_mu);
  std::cerr << line << "\n";
}

void NgfService::Finish(grpc::ServerUnaryReactor* reactor, const char* method,
                        const std::string& scene, std::chrono::steady_clock::time_point start,
                        const absl::Status& status) {
  Record(method, scene, start, status);
  reactor->Finish(ToGrpc(status));
}

template <typename Req, typename Rep, typename Body>
grpc::ServerUnaryReactor* NgfService::Run(grpc::CallbackServerContext* ctx, const char* method,
                                          const Req* req, Rep* rep, bool heavy, Body body) {
  const auto start = std::chrono::steady_clock::now();
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  absl::Status auth = Authorize(ctx);
  if (auth.ok() && !s_->accepting) auth = absl::UnavailableError("the server is shutting down");
  if (!auth.ok()) {
    Finish(reactor, method, SceneOf(req), start, auth);
    return reactor;
  }
  auto job = [this, ctx, method, req, rep, reactor, start, body] {
    absl::Status st = CallAlive(ctx, "before the call started");
    if (st.ok()) st = body(ctx, *req, rep);
    Finish(reactor, method, SceneOf(req), start, st);
  };
  if (heavy) {
    s_->pool->Submit(std::move(job));
  } else {
    job();
  }
  return reactor;
}

grpc::ServerUnaryReactor* NgfService::CreateScene(grpc::CallbackServerContext* ctx,
                                                  const v1::CreateSceneRequest* req,
                                                  v1::SceneInfo* rep) {
  return Run(ctx, "CreateScene", req, rep, true,
             [this](auto*, const auto& r, auto* o) { return DoCreateScene(r, o); });
}

grpc::ServerUnaryReactor* NgfService::Observe(grpc::CallbackServerContext* ctx,
                                              const v1::ObserveRequest* req,
                                              v1::ObserveReply* rep) {
  return Run(ctx, "Observe", req, rep, true,
             [this](auto* c, const auto& r, auto* o) { return DoObserve(c, r, o); });
}

grpc::ServerUnaryReactor* NgfService::PlanNext(grpc::CallbackServerContext* ctx,
                                               const v1::PlanNextRequest* req,
                                               v1::PlanNextReply* rep) {
  return Run(ctx, "PlanNext", req, rep, true,
             [this](auto* c, const auto& r, auto* o) { return DoPlanNext(c, r, o); });
}

grpc::ServerUnaryReactor* NgfService::Detect(grpc::CallbackServerContext* ctx,
                                             const v1::DetectRequest* req, v1::DetectReply* rep) {
  return Run(ctx, "Detect", req, rep, true,
             [this](auto* c, const auto& r, auto* o) { return DoDetect(c, r, o); });
}

grpc::ServerUnaryReactor* NgfService::ExportMesh(grpc::CallbackServerContext* ctx,
                                                 const v1::ExportMeshRequest* req,
                                                 v1::ExportMeshReply* rep) {
  return Run(ctx, "ExportMesh", req, rep, true,
             [this](auto* c, const auto& r, auto* o) { return DoExportMesh(c, r, o); });
}

grpc::ServerUnaryReactor* NgfService::RenderView(grpc::CallbackServerContext* ctx,
                                                 const v1::RenderViewRequest* req,
                                                 v1::RenderViewReply* rep) {
  return Run(ctx, "RenderView", req, rep, true,
             [this](auto* c, const auto& r, auto* o) { return DoRenderView(c, r, o); });
}

grpc::ServerUnaryReactor* NgfService::GetScene(grpc::CallbackServerContext* ctx,
                                               const v1::GetSceneRequest* req, v1::SceneInfo* rep) {
  return Run(ctx, "GetScene", req, rep, false,
             [this](auto*, const auto& r, auto* o) { return DoGetScene(r.scene_id(), o); });
}

grpc::ServerUnaryReactor* NgfService::ListScenes(grpc::CallbackServerContext* ctx,
                                                 const v1::ListScenesRequest* req,
                                                 v1::ListScenesReply* rep) {
  return Run(ctx, "ListScenes", req, rep, false, [this](auto*, const auto&, auto* o) {
    for (const auto& e : s_->registry->List()) *o->add_scenes() = CachedInfo(*e);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* NgfService::DeleteScene(grpc::CallbackServerContext* ctx,
                                                  const v1::DeleteSceneRequest* req,
                                                  v1::DeleteSceneReply* rep) {
  return Run(ctx, "DeleteScene", req, rep, false,
             [this](auto*, const auto& r, auto*) { return DoDeleteScene(r); });
}

grpc::ServerUnaryReactor* NgfService::SaveScene(grpc::CallbackServerContext* ctx,
                                                const v1::SaveSceneRequest* req,
                                                v1::SaveSceneReply* rep) {
  return Run(ctx, "SaveScene", req, rep, true,
             [this](auto* c, const auto& r, auto* o) { return DoSaveScene(c, r, o); });
}

grpc::ServerUnaryReactor* NgfService::LoadScene(grpc::CallbackServerContext* ctx,
                                                const v1::LoadSceneRequest* req,
                                                v1::SceneInfo* rep) {
  return Run(ctx, "LoadScene", req, rep, true,
             [this](auto*, const auto& r, auto* o) { return DoLoadScene(r, o); });
}

grpc::ServerUnaryReactor* NgfService::GetServerStats(grpc::CallbackServerContext* ctx,
                                                     const v1::GetServerStatsRequest* req,
                                                     v1::ServerStats* rep) {
  return Run(ctx, "GetServerStats", req, rep, false, [this](auto*, const auto&, auto* o) {
    FillServerStats(o);
    return absl::OkStatus();
  });
}

void NgfService::FillServerStats(v1::ServerStats* rep) const {
  for (const MethodStats& m : s_->stats.Snapshot()) {
    v1::RpcStats* r = rep->add_rpcs();
    r->set_method(m.method);
    r->set_calls(m.calls);
    r->set_errors(m.errors);
    r->set_mean_ms(m.mean_ms);
    r->set_p50_ms(m.p50_ms);
    r->set_p99_ms(m.p99_ms);
    r->set_max_ms(m.max_ms);
  }
  const auto scenes = s_->registry->List();
  rep->set_scenes(static_cast<uint32_t>(scenes.size()));
  uint64_t bytes = 0;
  for (const auto& e : scenes) bytes += static_cast<uint64_t>(e->memory_bytes.load());
  rep->set_scene_bytes(bytes);
  if (s_->store) {
    const SnapshotStats st = s_->store->stats();
    rep->set_snapshots(st.written);
    rep->set_snapshot_mean_ms(st.written ? st.total_ms / st.written : 0);
    rep->set_snapshot_last_bytes(st.last_bytes);
    rep->set_snapshot_errors(st.errors);
    rep->set_snapshot_last_serialize_ms(st.last_serialize_ms);
  }
  rep->set_uptime_s(MsSince(s_->started) / 1e3);
}

}  // namespace ngf::server
