// ngf-server: `ngf serve` as its own binary.
#include "ngf/server/server_flags.h"

int main(int argc, char** argv) { return ngf::server::ServerMain(argc, argv); }
