#include "ngf/client/client.h"

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <random>
#include <thread>

#include "absl/strings/str_cat.h"
#include "ngf/api/proto_convert.h"
#include "ngf/core/depth_units.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"

namespace ngf::client {
namespace {

using Clock = std::chrono::system_clock;

// grpc.health.v1 messages, encoded by hand (two fields): no generated code for them ships.
std::string HealthRequest(const std::string& service) {
  std::string out;
  if (service.empty()) return out;
  out.push_back(0x0A);  // field 1, length-delimited
  size_t n = service.size();
  while (n >= 0x80) {
    out.push_back(static_cast<char>((n & 0x7F) | 0x80));
    n >>= 7;
  }
  out.push_back(static_cast<char>(n));
  return out + service;
}

}  // namespace

absl::Status FromGrpc(const grpc::Status& s) {
  if (s.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), s.error_message());
}

absl::StatusOr<std::unique_ptr<NgfClient>> NgfClient::Connect(const ClientOptions& options) {
  if (options.max_attempts < 1 || options.max_attempts > 100) {
    return absl::InvalidArgumentError(
        absl::StrCat("client max_attempts: ", options.max_attempts, " not in [1, 100]"));
  }
  if (!(options.deadline_s > 0) || options.deadline_s > 86400) {
    return absl::InvalidArgumentError(
        absl::StrCat("client deadline_s: ", options.deadline_s, " not in (0, 86400]"));
  }
  std::shared_ptr<grpc::ChannelCredentials> creds;
  grpc::ChannelArguments args;
  if (!options.tls_ca_file.empty()) {
    NGF_ASSIGN_OR_RETURN(const std::string roots, io::ReadFile(options.tls_ca_file, 1 << 20));
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = roots;
    creds = grpc::SslCredentials(ssl);
    if (!options.tls_server_name.empty()) {
      args.SetSslTargetNameOverride(options.tls_server_name);
    }
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  args.SetMaxReceiveMessageSize(options.max_receive_bytes);
  args.SetMaxSendMessageSize(-1);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 20000);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  auto channel = grpc::CreateCustomChannel(options.address, creds, args);
  return std::unique_ptr<NgfClient>(new NgfClient(options, std::move(channel)));
}

NgfClient::NgfClient(ClientOptions options, std::shared_ptr<grpc::Channel> channel)
    : options_(std::move(options)),
      channel_(std::move(channel)),
      stub_(v1::Ngf::NewStub(channel_)) {}

void NgfClient::Prepare(grpc::ClientContext* ctx, Clock::time_point deadline) const {
  ctx->set_deadline(deadline);
  if (!options_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + options_.token);
}

template <typename Call>
absl::Status NgfClient::WithRetry(const char* method, Call call) {
  const auto deadline =
      Clock::now() + std::chrono::microseconds(static_cast<int64_t>(options_.deadline_s * 1e6));
  thread_local std::mt19937 rng(std::random_device{}());
  double backoff = options_.initial_backoff_s;
  for (int attempt = 1;; ++attempt) {
    grpc::ClientContext ctx;
    Prepare(&ctx, deadline);
    const grpc::Status st = call(&ctx);
    if (st.ok()) return absl::OkStatus();
    const bool retry =
        st.error_code() == grpc::StatusCode::UNAVAILABLE && attempt < options_.max_attempts;
    const double wait = backoff * std::uniform_real_distribution<double>(0.8, 1.2)(rng);
    const auto resume = Clock::now() + std::chrono::microseconds(static_cast<int64_t>(wait * 1e6));
    if (!retry || resume >= deadline) {
      absl::Status out = FromGrpc(st);
      return absl::Status(
          out.code(),
          absl::StrCat(method, ": ", out.message(),
                       attempt > 1 ? absl::StrCat(" (after ", attempt, " attempts)") : ""));
    }
    ++retries_;
    std::this_thread::sleep_until(resume);
    backoff = std::min(backoff * options_.multiplier, options_.max_backoff_s);
  }
}

#define NGF_UNARY(Method, Req, Rep)                                        \
  absl::StatusOr<Rep> NgfClient::Method(const Req& req) {                  \
    Rep rep;                                                               \
    NGF_RETURN_IF_ERROR(WithRetry(#Method, [&](grpc::ClientContext* ctx) { \
      rep.Clear();                                                         \
      return stub_->Method(ctx, req, &rep);                                \
    }));                                                                   \
    return rep;                                                            \
  }

NGF_UNARY(CreateScene, v1::CreateSceneRequest, v1::SceneInfo)
NGF_UNARY(Observe, v1::ObserveRequest, v1::ObserveReply)
NGF_UNARY(PlanNext, v1::PlanNextRequest, v1::PlanNextReply)
NGF_UNARY(Detect, v1::DetectRequest, v1::DetectReply)
NGF_UNARY(ExportMesh, v1::ExportMeshRequest, v1::ExportMeshReply)
NGF_UNARY(RenderView, v1::RenderViewRequest, v1::RenderViewReply)
NGF_UNARY(SaveScene, v1::SaveSceneRequest, v1::SaveSceneReply)
NGF_UNARY(LoadScene, v1::LoadSceneRequest, v1::SceneInfo)
#undef NGF_UNARY

absl::StatusOr<v1::SceneInfo> NgfClient::GetScene(const std::string& scene_id) {
  v1::GetSceneRequest req;
  req.set_scene_id(scene_id);
  v1::SceneInfo rep;
  NGF_RETURN_IF_ERROR(WithRetry(
      "GetScene", [&](grpc::ClientContext* ctx) { return stub_->GetScene(ctx, req, &rep); }));
  return rep;
}

absl::StatusOr<v1::ListScenesReply> NgfClient::ListScenes() {
  v1::ListScenesReply rep;
  NGF_RETURN_IF_ERROR(WithRetry("ListScenes", [&](grpc::ClientContext* ctx) {
    rep.Clear();
    return stub_->ListScenes(ctx, v1::ListScenesRequest(), &rep);
  }));
  return rep;
}

absl::Status NgfClient::DeleteScene(const std::string& scene_id, bool keep_state) {
  v1::DeleteSceneRequest req;
  req.set_scene_id(scene_id);
  req.set_keep_state(keep_state);
  v1::DeleteSceneReply rep;
  return WithRetry("DeleteScene",
                   [&](grpc::ClientContext* ctx) { return stub_->DeleteScene(ctx, req, &rep); });
}

absl::StatusOr<v1::ServerStats> NgfClient::GetServerStats() {
  v1::ServerStats rep;
  NGF_RETURN_IF_ERROR(WithRetry("GetServerStats", [&](grpc::ClientContext* ctx) {
    rep.Clear();
    return stub_->GetServerStats(ctx, v1::GetServerStatsRequest(), &rep);
  }));
  return rep;
}

absl::StatusOr<v1::ObserveReply> NgfClient::ObserveStream(const v1::ObserveRequest& req,
                                                          int64_t chunk_bytes) {
  if (chunk_bytes < 1024) {
    return absl::InvalidArgumentError(absl::StrCat("chunk_bytes: ", chunk_bytes, " is under 1024"));
  }
  v1::ObserveRequest header = req;
  header.mutable_depth()->clear_data();
  header.mutable_color()->clear_data();
  const std::string& depth = req.depth().data();
  const std::string& color = req.color().data();
  v1::ObserveReply rep;
  NGF_RETURN_IF_ERROR(WithRetry("ObserveStream", [&](grpc::ClientContext* ctx) {
    rep.Clear();
    auto writer = stub_->ObserveStream(ctx, &rep);
    v1::ObserveChunk chunk;
    *chunk.mutable_header() = header;
    size_t d = 0, c = 0;
    bool first = true;
    while (first || d < depth.size() || c < color.size()) {
      const size_t take_d = std::min<size_t>(depth.size() - d, chunk_bytes);
      const size_t take_c = std::min<size_t>(color.size() - c, chunk_bytes - take_d);
      chunk.set_depth_data(depth.substr(d, take_d));
      chunk.set_color_data(color.substr(c, take_c));
      d += take_d;
      c += take_c;
      if (!writer->Write(chunk)) break;  // the server ended the call: Finish says why
      chunk.clear_header();
      first = false;
    }
    writer->WritesDone();
    return writer->Finish();
  }));
  return rep;
}

absl::StatusOr<v1::ObserveRequest> MakeObserveRequest(const std::string& scene_id,
                                                      const RgbdFrame& frame, DepthWire wire) {
  NGF_RETURN_IF_ERROR(frame.Validate());
  v1::ObserveRequest req;
  req.set_scene_id(scene_id);
  api::ToProto(frame.intrinsics, req.mutable_intrinsics());
  api::ToProto(frame.T_W_C, req.mutable_t_w_c());
  v1::DepthImage* d = req.mutable_depth();
  d->set_width(static_cast<uint32_t>(frame.depth_m.width()));
  d->set_height(static_cast<uint32_t>(frame.depth_m.height()));
  d->set_depth_scale_m(0.001);
  if (wire == DepthWire::kPng16) {
    d->set_encoding(v1::DEPTH_PNG16);
    NGF_ASSIGN_OR_RETURN(*d->mutable_data(), io::EncodeDepthPng(frame.depth_m));
  } else {
    d->set_encoding(v1::DEPTH_RAW_Z16);
    std::string* bytes = d->mutable_data();
    bytes->resize(frame.depth_m.num_pixels() * 2);
    for (size_t i = 0; i < frame.depth_m.num_pixels(); ++i) {
      const uint16_t mm = MetresToMm(frame.depth_m.data()[i]);
      (*bytes)[2 * i] = static_cast<char>(mm & 0xFF);
      (*bytes)[2 * i + 1] = static_cast<char>(mm >> 8);
    }
  }
  if (!frame.rgb.empty()) {
    if (wire == DepthWire::kPng16) {
      v1::ColorImage* c = req.mutable_color();
      c->set_width(static_cast<uint32_t>(frame.rgb.width()));
      c->set_height(static_cast<uint32_t>(frame.rgb.height()));
      c->set_encoding(v1::COLOR_PNG);
      NGF_ASSIGN_OR_RETURN(*c->mutable_data(), io::EncodeColorPng(frame.rgb));
    } else {
      api::ToProto(frame.rgb, req.mutable_color());
    }
  }
  return req;
}

absl::StatusOr<v1::ObserveReply> NgfClient::ObserveFrame(const std::string& scene_id,
                                                         const RgbdFrame& frame, DepthWire wire) {
  NGF_ASSIGN_OR_RETURN(const v1::ObserveRequest req, MakeObserveRequest(scene_id, frame, wire));
  const int64_t bytes = static_cast<int64_t>(req.depth().data().size() + req.color().data().size());
  if (bytes > options_.stream_above_bytes) return ObserveStream(req);
  return Observe(req);
}

absl::StatusOr<bool> NgfClient::Healthy(const std::string& service) {
  grpc::GenericStub generic(channel_);
  grpc::ByteBuffer reply;
  const std::string request = HealthRequest(service);
  grpc::Slice slice(request);
  grpc::ByteBuffer buffer(&slice, 1);
  grpc::Status st;
  NGF_RETURN_IF_ERROR(WithRetry("Health.Check", [&](grpc::ClientContext* ctx) {
    std::mutex mu;
    std::condition_variable cv;
    bool done = false;
    generic.UnaryCall(ctx, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &buffer, &reply,
                      [&](grpc::Status s) {
                        std::lock_guard<std::mutex> lock(mu);
                        st = std::move(s);
                        done = true;
                        cv.notify_all();
                      });
    std::unique_lock<std::mutex> lock(mu);
    cv.wait(lock, [&] { return done; });
    return st;
  }));
  std::vector<grpc::Slice> slices;
  NGF_RETURN_IF_ERROR(FromGrpc(reply.Dump(&slices)));
  std::string bytes;
  for (const grpc::Slice& s : slices)
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  // HealthCheckResponse { ServingStatus status = 1; }: SERVING = 1.
  return bytes.size() >= 2 && bytes[0] == 0x08 && bytes[1] == 0x01;
}

}  // namespace ngf::client
