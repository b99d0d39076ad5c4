// The C++ client of ngf-server (proto/ngf/v1/ngf.proto): typed calls with a deadline each and
// retry with exponential backoff on UNAVAILABLE.
//
//   ClientOptions o;  o.address = "robot-pc:50051";  o.token = "…";
//   auto client = NgfClient::Connect(o);
//   auto scene = (*client)->CreateScene(request);          // v1::SceneInfo
//   (*client)->ObserveFrame("table", frame);                // encodes an engine RgbdFrame
//   auto plan = (*client)->PlanNext(plan_request);
//
// Retries: a call that fails with UNAVAILABLE (no connection, server restarting or shutting
// down — the server refuses such calls before changing anything) is retried up to
// max_attempts times, waiting initial_backoff_s · multiplier^k (capped at max_backoff_s) with
// ±20 % jitter, always within the call's deadline. Every other error is returned at once, with
// the server's message. Keepalive pings every 20 s, also without calls, as the server permits.
//
// Thread safety: an NgfClient may be shared by threads (gRPC channels and stubs are).
#ifndef NGF_CLIENT_CLIENT_H_
#define NGF_CLIENT_CLIENT_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/v1/ngf.grpc.pb.h"

namespace ngf::client {

struct ClientOptions {
  std::string address = "127.0.0.1:50051";
  std::string token;            // bearer token ("" = none)
  std::string tls_ca_file;      // PEM roots: TLS when set ("" = plaintext)
  std::string tls_server_name;  // overrides the name checked in the certificate
  double deadline_s = 120;      // per call (Observe and PlanNext may take seconds)
  int max_attempts = 5;         // UNAVAILABLE retries included
  double initial_backoff_s = 0.1, multiplier = 2.0, max_backoff_s = 2.0;
  int max_receive_bytes = 256 << 20;  // meshes and scene states can be large
  // ObserveFrame streams a frame whose encoded bytes exceed this (ObserveStream, 1 MiB chunks).
  int64_t stream_above_bytes = 3 << 20;
};

enum class DepthWire { kRawZ16, kPng16 };  // how ObserveFrame sends depth (colour: RGB8 / PNG)

class NgfClient {
 public:
  static absl::StatusOr<std::unique_ptr<NgfClient>> Connect(const ClientOptions& options);

  absl::StatusOr<v1::SceneInfo> CreateScene(const v1::CreateSceneRequest& req);
  absl::StatusOr<v1::ObserveReply> Observe(const v1::ObserveRequest& req);
  // The request's frame sent as chunks of `chunk_bytes`.
  absl::StatusOr<v1::ObserveReply> ObserveStream(const v1::ObserveRequest& req,
                                                 int64_t chunk_bytes = 1 << 20);
  // Encodes `frame` (depth in millimetres, as Z16 or 16-bit PNG; colour as RGB8 or PNG) and
  // observes it, streamed when larger than stream_above_bytes.
  absl::StatusOr<v1::ObserveReply> ObserveFrame(const std::string& scene_id, const RgbdFrame& frame,
                                                DepthWire wire = DepthWire::kRawZ16);
  absl::StatusOr<v1::PlanNextReply> PlanNext(const v1::PlanNextRequest& req);
  absl::StatusOr<v1::DetectReply> Detect(const v1::DetectRequest& req);
  absl::StatusOr<v1::ExportMeshReply> ExportMesh(const v1::ExportMeshRequest& req);
  absl::StatusOr<v1::RenderViewReply> RenderView(const v1::RenderViewRequest& req);
  absl::StatusOr<v1::SceneInfo> GetScene(const std::string& scene_id);
  absl::StatusOr<v1::ListScenesReply> ListScenes();
  absl::Status DeleteScene(const std::string& scene_id, bool keep_state = false);
  absl::StatusOr<v1::SaveSceneReply> SaveScene(const v1::SaveSceneRequest& req);
  absl::StatusOr<v1::SceneInfo> LoadScene(const v1::LoadSceneRequest& req);
  absl::StatusOr<v1::ServerStats> GetServerStats();
  // grpc.health.v1.Health/Check of `service` ("" = the server): true when SERVING.
  absl::StatusOr<bool> Healthy(const std::string& service = "");

  const ClientOptions& options() const { return options_; }
  // How many retries the calls made so far needed in all.
  int64_t retries() const { return retries_; }

 private:
  NgfClient(ClientOptions options, std::shared_ptr<grpc::Channel> channel);
  template <typename Call>
  absl::Status WithRetry(const char* method, Call call);
  void Prepare(grpc::ClientContext* ctx, std::chrono::system_clock::time_point deadline) const;

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Ngf::Stub> stub_;
  std::atomic<int64_t> retries_{0};
};

// An ObserveRequest carrying `frame` (encodings as ObserveFrame).
absl::StatusOr<v1::ObserveRequest> MakeObserveRequest(const std::string& scene_id,
                                                      const RgbdFrame& frame,
                                                      DepthWire wire = DepthWire::kRawZ16);

// absl::Status of a gRPC status (same code, same message).
absl::Status FromGrpc(const grpc::Status& s);

}  // namespace ngf::client

#endif  // NGF_CLIENT_CLIENT_H_
