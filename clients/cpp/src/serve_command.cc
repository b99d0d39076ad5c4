// ngf serve: the gRPC server (the same flags as the ngf-server binary).
#include "ngf/cli/commands.h"
#include "ngf/server/server_flags.h"

namespace ngf::cli {

int RunServeCommand(int argc, char** argv) {
  // argv[1] is "serve": ServerMain parses from argv[1] on.
  return server::ServerMain(argc - 1, argv + 1);
}

}  // namespace ngf::cli
