#include "ngf/cli/commands.h"

int main(int argc, char** argv) { return ngf::cli::Main(argc, argv); }
