#include "ngf/server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>

#include <csignal>
#include <iostream>
#include <thread>

#include "ngf/core/status.h"
#include "ngf/graspness/geometric_model.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/io/file.h"
#include "service.h"

namespace ngf::server {

struct NgfServer::Impl {
  ServiceState state;
  std::unique_ptr<NgfService> service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  int restored = 0;
  std::once_flag shutdown_once;
};

namespace {

void LogLine(const std::string& text) { std::cerr << text << "\n"; }

absl::Status LoadModels(ServiceState& s) {
  NGF_ASSIGN_OR_RETURN(s.geometric, graspness::GeometricGraspnessModel::Create());
  const std::string path = s.config.graspness_model.empty() ? graspness::DefaultGraspnessModelPath()
                                                            : s.config.graspness_model;
  auto onnx = graspness::OnnxGraspnessModel::Load(path);
  if (onnx.ok()) {
    s.onnx = *std::move(onnx);
  } else if (!s.config.graspness_model.empty()) {
    return onnx.status();  // asked for explicitly: refuse to start
  } else {
    s.onnx_error = std::string(onnx.status().message());
    LogLine(absl::StrCat("{\"event\":\"warning\",\"what\":\"no ONNX graspness model: ",
                         io::EscapeForMessage(s.onnx_error, 200), "\"}"));
  }
  return absl::OkStatus();
}

// Loads every scene of the state directory into the registry.
int RestoreScenes(ServiceState& s) {
  auto ids = s.store->ListSaved();
  if (!ids.ok()) {
    LogLine(absl::StrCat("{\"event\":\"restore_failed\",\"error\":\"",
                         io::EscapeForMessage(ids.status().message(), 200), "\"}"));
    return 0;
  }
  int restored = 0;
  for (const std::string& id : *ids) {
    const absl::Status st = [&]() -> absl::Status {
      NGF_ASSIGN_OR_RETURN(const SceneMeta meta, s.store->ReadMeta(id));
      NGF_ASSIGN_OR_RETURN(auto model, ModelNamed(s, meta.graspness_model));
      NGF_ASSIGN_OR_RETURN(
          auto sc, scene::Scene::Load(s.store->StatePath(id), model, s.config.max_plane_bytes()));
      const int views = sc->num_views();
      const int64_t bytes = sc->memory().total();
      NGF_ASSIGN_OR_RETURN(auto entry, s.registry->Add(id, std::move(sc), meta.intrinsics));
      entry->saved_views = views;
      entry->memory_bytes = bytes;
      std::shared_lock<std::shared_timed_mutex> lock(entry->mu);
      RefreshInfo(*entry);
      return absl::OkStatus();
    }();
    if (st.ok()) {
      ++restored;
      LogLine(absl::StrCat("{\"event\":\"restored\",\"scene\":\"", id, "\"}"));
    } else {
      LogLine(absl::StrCat("{\"event\":\"restore_failed\",\"scene\":\"", id, "\",\"error\":\"",
                           io::EscapeForMessage(st.message(), 300), "\"}"));
    }
  }
  return restored;
}

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> Credentials(const ServerConfig& c) {
  if (c.tls_cert_file.empty()) return grpc::InsecureServerCredentials();
  NGF_ASSIGN_OR_RETURN(const std::string cert, io::ReadFile(c.tls_cert_file, 1 << 20));
  NGF_ASSIGN_OR_RETURN(const std::string key, io::ReadFile(c.tls_key_file, 1 << 20));
  grpc::SslServerCredentialsOptions opts;
  opts.pem_key_cert_pairs.push_back({key, cert});
  return grpc::SslServerCredentials(opts);
}

}  // namespace

NgfServer::NgfServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

NgfServer::~NgfServer() { Shutdown(); }

absl::StatusOr<std::unique_ptr<NgfServer>> NgfServer::Start(const ServerConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  auto impl = std::make_unique<Impl>();
  ServiceState& s = impl->state;
  s.config = config;
  s.registry = std::make_unique<SceneRegistry>(config.max_scenes);
  NGF_RETURN_IF_ERROR(LoadModels(s));
  if (!config.state_dir.empty()) {
    NGF_ASSIGN_OR_RETURN(s.store, StateStore::Open(config.state_dir, config.log_requests));
    impl->restored = RestoreScenes(s);
  }
  s.pool = std::make_unique<WorkPool>(config.workers);
  impl->service = std::make_unique<NgfService>(&s);
  NGF_ASSIGN_OR_RETURN(auto creds, Credentials(config));

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.address, creds, &impl->port);
  builder.RegisterService(impl->service.get());
  builder.SetMaxReceiveMessageSize(config.max_receive_bytes);
  builder.SetMaxSendMessageSize(-1);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 0);
  // A second server on a port in use fails to start instead of sharing it.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  impl->server = builder.BuildAndStart();
  if (impl->server == nullptr || impl->port == 0) {
    return absl::UnavailableError(absl::StrCat("address: cannot listen on '", config.address, "'"));
  }
  impl->server->GetHealthCheckService()->SetServingStatus(true);
  impl->server->GetHealthCheckService()->SetServingStatus("ngf.v1.Ngf", true);
  return std::unique_ptr<NgfServer>(new NgfServer(std::move(impl)));
}

int NgfServer::port() const { return impl_->port; }
int NgfServer::restored_scenes() const { return impl_->restored; }

void NgfServer::Shutdown() {
  std::call_once(impl_->shutdown_once, [this] {
    Impl& m = *impl_;
    m.server->GetHealthCheckService()->SetServingStatus(false);
    m.server->GetHealthCheckService()->SetServingStatus("ngf.v1.Ngf", false);
    m.state.accepting = false;
    const auto grace =
        std::chrono::microseconds(static_cast<int64_t>(m.state.config.shutdown_grace_s * 1e6));
    m.server->Shutdown(std::chrono::system_clock::now() + grace);
    m.state.pool->Stop();
    if (m.state.store) m.state.store->Flush();
  });
}

void NgfServer::Wait() { impl_->server->Wait(); }

namespace {
std::atomic<int> g_signal{0};
void OnSignal(int sig) { g_signal = sig; }
}  // namespace

absl::Status RunServerUntilSignal(const ServerConfig& config) {
  NGF_ASSIGN_OR_RETURN(auto server, NgfServer::Start(config));
  std::string host = config.address.substr(0, config.address.rfind(':'));
  std::cout << "ngf-server listening on " << host << ":" << server->port() << " ("
            << server->restored_scenes() << " scenes restored)" << std::endl;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  while (g_signal == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  LogLine(absl::StrCat("{\"event\":\"shutdown\",\"signal\":", g_signal.load(), "}"));
  server->Shutdown();
  return absl::OkStatus();
}

}  // namespace ngf::server
