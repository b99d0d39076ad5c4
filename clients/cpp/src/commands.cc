#include "ngf/cli/commands.h"

#include <cstdlib>
#include <cstring>
#include <iostream>

namespace ngf::cli {
namespace {

void PrintUsage() {
  std::cout
      << "usage: ngf <command> [args]\n\n"
         "commands:\n"
         "  demo              simulated scene end to end (the README's first command)\n"
         "  sim scene         generate a simulated tabletop scene (objects and poses)\n"
         "  sim render        render RGB-D + labels of views of a simulated scene\n"
         "  sim export-graspnet  export a simulated scene as a GraspNet-1Billion folder\n"
         "  map               map views of a simulated scene into a Neural Graspness Field\n"
         "  labels            build grasp-label caches (objects, scene collisions, graspness)\n"
         "  eval              score a grasp .npy against a scene (GraspNet AP protocol)\n"
         "  bench <name>      macro benchmarks (ngf bench --help lists them)\n\n"
         "Every command takes --help.\n";
}

}  // namespace

std::string ResolveObjectsDir(const Args& args) {
  if (args.Has("objects")) return args.GetString("objects", "");
  if (const char* env = std::getenv("NGF_OBJECTS_DIR"); env && *env) return env;
  if (const char* env = std::getenv("NGF_SHARED_DIR"); env && *env) {
    return std::string(env) + "/data/objects";
  }
  return std::string(NGF_DEFAULT_SHARED_DIR) + "/data/objects";
}

int Main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "help") == 0) {
    PrintUsage();
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  if (cmd == "sim") return RunSimCommand(argc, argv);
  if (cmd == "bench") return RunBenchCommand(argc, argv);
  if (cmd == "demo") return RunDemoCommand(argc, argv);
  if (cmd == "map") return RunMapCommand(argc, argv);
  if (cmd == "labels") return RunLabelsCommand(argc, argv);
  if (cmd == "eval") return RunEvalCommand(argc, argv);
  std::cerr << "ngf: unknown command '" << cmd << "'\n";
  PrintUsage();
  return 2;
}

}  // namespace ngf::cli
