// ngf-server: the gRPC server of proto/ngf/v1/ngf.proto over the engine (DESIGN §7).
//
//   ServerConfig config;                 // address, workers, limits, state dir, auth, TLS
//   auto server = NgfServer::Start(config);
//   (*server)->port();                   // the bound port (config may ask for port 0)
//   (*server)->Shutdown();               // or Wait() until someone else shuts it down
//
// Start loads the graspness models, restores every scene of the state directory (a scene that
// fails to load is logged and skipped, its file kept), then serves: the ngf.v1.Ngf service,
// grpc.health.v1.Health ("" and "ngf.v1.Ngf" SERVING) and server reflection. The receive limit
// is config.max_receive_bytes (a 1280×720 RGB-D frame is 4.6 MB, over gRPC's 4 MiB default).
// Keepalive: pings from clients are accepted every ≥ 10 s, also without calls.
//
// Shutdown (also on SIGINT / SIGTERM in RunServerUntilSignal): health NOT_SERVING, new calls
// refused with UNAVAILABLE, running calls get config.shutdown_grace_s, the work pool drains,
// pending snapshots are written. Thread safety: Shutdown and Wait may be called from any thread.
#ifndef NGF_SERVER_SERVER_H_
#define NGF_SERVER_SERVER_H_

#include <memory>

#include "absl/status/statusor.h"
#include "ngf/server/server_config.h"

namespace ngf::server {

class NgfServer {
 public:
  static absl::StatusOr<std::unique_ptr<NgfServer>> Start(const ServerConfig& config);
  ~NgfServer();  // Shutdown()
  int port() const;
  int restored_scenes() const;
  void Shutdown();
  void Wait();

 private:
  struct Impl;
  explicit NgfServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Starts a server and serves until SIGINT or SIGTERM, then shuts it down. Prints the bound
// address on stdout ("ngf-server listening on HOST:PORT").
absl::Status RunServerUntilSignal(const ServerConfig& config);

}  // namespace ngf::server

#endif  // NGF_SERVER_SERVER_H_
