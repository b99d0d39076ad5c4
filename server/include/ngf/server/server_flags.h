// The command line of `ngf-server` and `ngf serve` (one parser for both).
#ifndef NGF_SERVER_SERVER_FLAGS_H_
#define NGF_SERVER_SERVER_FLAGS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/server/server_config.h"

namespace ngf::server {

// Flags (each --name VALUE or --name=VALUE):
//   --address HOST:PORT   --workers N   --max-scenes N   --max-scene-bytes B
//   --max-image-pixels P  --max-receive-bytes B   --state-dir DIR
//   --token-file FILE (or env NGF_SERVER_TOKEN)   --tls-cert FILE --tls-key FILE
//   --graspness-model FILE.onnx   --quiet (no request log)   --shutdown-grace S
// Errors name the flag and the value.
absl::StatusOr<ServerConfig> ParseServerFlags(const std::vector<std::string>& args);
std::string ServerUsage();
// Parses argv[1..], runs the server until SIGINT / SIGTERM; the process exit code.
int ServerMain(int argc, char** argv);

}  // namespace ngf::server

#endif  // NGF_SERVER_SERVER_FLAGS_H_
