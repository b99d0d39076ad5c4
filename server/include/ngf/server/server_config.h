// The configuration of one ngf-server process (flags of `ngf-server` / `ngf serve`).
#ifndef NGF_SERVER_SERVER_CONFIG_H_
#define NGF_SERVER_SERVER_CONFIG_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"

namespace ngf::server {

struct ServerConfig {
  // host:port to listen on; port 0 picks a free one (NgfServer::port()).
  std::string address = "127.0.0.1:50051";
  int workers = 2;  // threads running Observe / PlanNext / Detect / … (1–256)
  // Limits (RESOURCE_EXHAUSTED beyond them).
  int max_scenes = 64;
  int64_t max_scene_bytes = int64_t{2} << 30;  // per scene (field, optimiser, keyframes)
  // A third of max_scene_bytes: the field's planes, which the optimiser's two moments may
  // match; a scene created or loaded with larger planes is refused before they are allocated.
  uint64_t max_plane_bytes() const { return static_cast<uint64_t>(max_scene_bytes) / 3; }
  int64_t max_image_pixels = 2048 * 2048;  // per frame
  int max_receive_bytes = 64 << 20;        // per message (a 1280×720 RGB-D is 4.6 MB)
  // Where each scene is snapshotted after every Observe and restored from at start ("" = off).
  std::string state_dir;
  // Bearer token every call must carry ("" = no auth); read from a file, never a flag value.
  std::string token;
  // TLS: PEM files of the server's certificate chain and key ("" = plaintext).
  std::string tls_cert_file, tls_key_file;
  // The ONNX graspness network ("" = models/graspness.onnx of the install).
  std::string graspness_model;
  bool log_requests = true;     // one JSON line per RPC on stderr
  double shutdown_grace_s = 5;  // Shutdown: running calls get this long to finish
  absl::Status Validate() const;
};

}  // namespace ngf::server

#endif  // NGF_SERVER_SERVER_CONFIG_H_
