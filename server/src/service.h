// The gRPC service of ngf-server (proto/ngf/v1/ngf.proto): request checks, the scene registry
// and the state store wired to the engine's Scene. Internal to the server library.
//
// Threads: handlers run on gRPC's callback threads and do only cheap work there (auth, the
// registry); anything that touches a field (Observe, PlanNext, Detect, RenderView, ExportMesh,
// SaveScene, LoadScene, CreateScene) is queued on the WorkPool and finishes its reactor from
// the worker. Before a queued call starts, and while it waits for its scene's lock, the call's
// deadline and cancellation are checked (DEADLINE_EXCEEDED / CANCELLED, nothing changed); an
// engine call that has started runs to its end.
#ifndef NGF_SERVER_SERVICE_H_
#define NGF_SERVER_SERVICE_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>

#include "ngf/api/proto_convert.h"
#include "ngf/graspness/graspness_model.h"
#include "ngf/server/rpc_stats.h"
#include "ngf/server/scene_registry.h"
#include "ngf/server/server_config.h"
#include "ngf/server/state_store.h"
#include "ngf/server/work_pool.h"
#include "ngf/v1/ngf.grpc.pb.h"

namespace ngf::server {

using api::DecodeObserve;
using api::FrameLimits;
using api::FromProto;
using api::ToProto;
using api::ValidateSceneId;

// What every handler shares.
struct ServiceState {
  ServerConfig config;
  std::unique_ptr<SceneRegistry> registry;
  std::unique_ptr<StateStore> store;  // null without --state-dir
  RpcStats stats;
  std::unique_ptr<WorkPool> pool;
  std::shared_ptr<const graspness::GraspnessModel> onnx;  // null when it failed to load
  std::string onnx_error;                                 // why
  std::shared_ptr<const graspness::GraspnessModel> geometric;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::atomic<bool> accepting{true};
  FrameLimits limits() const { return FrameLimits{config.max_image_pixels}; }
};

class NgfService final : public v1::Ngf::CallbackService {
 public:
  explicit NgfService(ServiceState* state) : s_(state) {}

  grpc::ServerUnaryReactor* CreateScene(grpc::CallbackServerContext* ctx,
                                        const v1::CreateSceneRequest* req,
                                        v1::SceneInfo* rep) override;
  grpc::ServerUnaryReactor* Observe(grpc::CallbackServerContext* ctx, const v1::ObserveRequest* req,
                                    v1::ObserveReply* rep) override;
  grpc::ServerReadReactor<v1::ObserveChunk>* ObserveStream(grpc::CallbackServerContext* ctx,
                                                           v1::ObserveReply* rep) override;
  grpc::ServerUnaryReactor* PlanNext(grpc::CallbackServerContext* ctx,
                                     const v1::PlanNextRequest* req,
                                     v1::PlanNextReply* rep) override;
  grpc::ServerUnaryReactor* Detect(grpc::CallbackServerContext* ctx, const v1::DetectRequest* req,
                                   v1::DetectReply* rep) override;
  grpc::ServerUnaryReactor* ExportMesh(grpc::CallbackServerContext* ctx,
                                       const v1::ExportMeshRequest* req,
                                       v1::ExportMeshReply* rep) override;
  grpc::ServerUnaryReactor* RenderView(grpc::CallbackServerContext* ctx,
                                       const v1::RenderViewRequest* req,
                                       v1::RenderViewReply* rep) override;
  grpc::ServerUnaryReactor* GetScene(grpc::CallbackServerContext* ctx,
                                     const v1::GetSceneRequest* req, v1::SceneInfo* rep) override;
  grpc::ServerUnaryReactor* ListScenes(grpc::CallbackServerContext* ctx,
                                       const v1::ListScenesRequest* req,
                                       v1::ListScenesReply* rep) override;
  grpc::ServerUnaryReactor* DeleteScene(grpc::CallbackServerContext* ctx,
                                        const v1::DeleteSceneRequest* req,
                                        v1::DeleteSceneReply* rep) override;
  grpc::ServerUnaryReactor* SaveScene(grpc::CallbackServerContext* ctx,
                                      const v1::SaveSceneRequest* req,
                                      v1::SaveSceneReply* rep) override;
  grpc::ServerUnaryReactor* LoadScene(grpc::CallbackServerContext* ctx,
                                      const v1::LoadSceneRequest* req, v1::SceneInfo* rep) override;
  grpc::ServerUnaryReactor* GetServerStats(grpc::CallbackServerContext* ctx,
                                           const v1::GetServerStatsRequest* req,
                                           v1::ServerStats* rep) override;

  // The calls' bodies (on a worker, or inline for the cheap ones). Public for ObserveStream's
  // reactor.
  absl::Status DoObserve(grpc::CallbackServerContext* ctx, const v1::ObserveRequest& req,
                         v1::ObserveReply* rep);
  // Records the call in the statistics and the log, then finishes it.
  void Finish(grpc::ServerUnaryReactor* reactor, const char* method, const std::string& scene,
              std::chrono::steady_clock::time_point start, const absl::Status& status);
  void Record(const char* method, const std::string& scene,
              std::chrono::steady_clock::time_point start, const absl::Status& status);
  absl::Status Authorize(grpc::CallbackServerContext* ctx) const;
  ServiceState* state() { return s_; }

 private:
  template <typename Req, typename Rep, typename Body>
  grpc::ServerUnaryReactor* Run(grpc::CallbackServerContext* ctx, const char* method,
                                const Req* req, Rep* rep, bool heavy, Body body);

  absl::Status DoCreateScene(const v1::CreateSceneRequest& req, v1::SceneInfo* rep);
  absl::Status DoPlanNext(grpc::CallbackServerContext* ctx, const v1::PlanNextRequest& req,
                          v1::PlanNextReply* rep);
  absl::Status DoDetect(grpc::CallbackServerContext* ctx, const v1::DetectRequest& req,
                        v1::DetectReply* rep);
  absl::Status DoExportMesh(grpc::CallbackServerContext* ctx, const v1::ExportMeshRequest& req,
                            v1::ExportMeshReply* rep);
  absl::Status DoRenderView(grpc::CallbackServerContext* ctx, const v1::RenderViewRequest& req,
                            v1::RenderViewReply* rep);
  absl::Status DoGetScene(const std::string& id, v1::SceneInfo* rep);
  absl::Status DoDeleteScene(const v1::DeleteSceneRequest& req);
  absl::Status DoSaveScene(grpc::CallbackServerContext* ctx, const v1::SaveSceneRequest& req,
                           v1::SaveSceneReply* rep);
  absl::Status DoLoadScene(const v1::LoadSceneRequest& req, v1::SceneInfo* rep);
  void FillServerStats(v1::ServerStats* rep) const;

  ServiceState* s_;
};

// SceneInfo of an entry; the caller holds the entry's lock (shared or exclusive).
void FillSceneInfo(const SceneEntry& e, v1::SceneInfo* info);
// Recomputes the entry's cached info (SceneEntry::info) and returns it; the caller holds the
// entry's lock (shared or exclusive), after every change of the scene.
v1::SceneInfo RefreshInfo(SceneEntry& e);
// The cached info with the current saved_views (no scene lock needed).
v1::SceneInfo CachedInfo(SceneEntry& e);
// The model of a graspness source (null for NONE); FAILED_PRECONDITION when the ONNX model
// could not be loaded.
absl::StatusOr<std::shared_ptr<const graspness::GraspnessModel>> ModelFor(
    const ServiceState& s, v1::GraspnessSource source);
// The model whose name() is `name` ("" = none).
absl::StatusOr<std::shared_ptr<const graspness::GraspnessModel>> ModelNamed(
    const ServiceState& s, const std::string& name);

}  // namespace ngf::server

#endif  // NGF_SERVER_SERVICE_H_
