#include "ngf/cli/commands.h"

#include <csignal>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <new>
#include <string>

#include "absl/strings/str_join.h"
#include "ngf/core/cpu.h"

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
         "  dataset           training data of the graspness network (NPY per scene)\n"
         "  detect            map views and detect 6-DoF grasps (.npy + gripper PLY)\n"
         "  eval              score a grasp .npy against a scene (GraspNet AP protocol)\n"
         "  plan              score candidate next views of a saved scene (next best view)\n"
         "  serve             the gRPC server (ngf-server; --help lists its flags)\n"
         "  scene <verb>      the server's calls: list, create, observe, plan, detect, export,\n"
         "                    save, load, delete, stats, health (--server HOST:PORT)\n"
         "  active-grasp      camera + robot + server: observe, plan, move, ..., grasp\n"
         "  bench <name>      macro benchmarks (ngf bench --help lists them)\n"
         "  --version         version, CPU and the kernel ISA in use\n\n"
         "Every command takes --help. NGF_ISA=generic|avx2|avx512 (environment) forces the\n"
         "kernels of a lower ISA than the CPU's best.\n";
}

std::string IsaList(const std::vector<Isa>& isas) {
  return absl::StrJoin(isas, ", ", [](std::string* out, Isa i) { out->append(IsaName(i)); });
}

void PrintVersion() {
  std::vector<Isa> compiled;
  for (Isa isa : {Isa::kGeneric, Isa::kAvx2, Isa::kAvx512}) {
    if (IsaCompiled(isa)) compiled.push_back(isa);
  }
  std::cout << "ngf " << NGF_VERSION << "\n"
            << "cpu: " << HostCpu().Description() << "\n"
            << "kernel isa: " << IsaName(ActiveIsa()) << " (runnable " << IsaList(RunnableIsas())
            << "; compiled " << IsaList(compiled) << ")\n"
            << "compiler: " << __VERSION__ << "\n";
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

namespace {

int Dispatch(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "help") == 0) {
    PrintUsage();
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  if (const absl::Status isa = IsaEnvironmentStatus(); !isa.ok()) {
    std::cerr << "ngf: " << isa.message() << "\n";
    return 2;
  }
  if (cmd == "--version" || cmd == "version") {
    PrintVersion();
    return 0;
  }
  if (cmd == "sim") return RunSimCommand(argc, argv);
  if (cmd == "bench") return RunBenchCommand(argc, argv);
  if (cmd == "demo") return RunDemoCommand(argc, argv);
  if (cmd == "map") return RunMapCommand(argc, argv);
  if (cmd == "labels") return RunLabelsCommand(argc, argv);
  if (cmd == "dataset") return RunDatasetCommand(argc, argv);
  if (cmd == "detect") return RunDetectCommand(argc, argv);
  if (cmd == "eval") return RunEvalCommand(argc, argv);
  if (cmd == "plan") return RunPlanCommand(argc, argv);
  if (cmd == "serve") return RunServeCommand(argc, argv);
  if (cmd == "scene") return RunSceneCommand(argc, argv);
  if (cmd == "active-grasp") return RunActiveGraspCommand(argc, argv);
  std::cerr << "ngf: unknown command '" << cmd << "'\n";
  PrintUsage();
  return 2;
}

}  // namespace

int FailCommand(std::string_view command, const absl::Status& st) {
  std::cerr << "ngf " << command << ": " << st.message() << "\n";
  return st.code() == absl::StatusCode::kInvalidArgument ||
                 st.code() == absl::StatusCode::kOutOfRange
             ? 2
             : 1;
}

int Main(int argc, char** argv) {
  // A write past the file-size limit (ulimit -f) then fails with EFBIG, which the atomic writer
  // reports with the path (the old file kept), instead of SIGXFSZ killing the process.
  std::signal(SIGXFSZ, SIG_IGN);
  // The engine reports errors as Status; an exception reaching here is a bug (or memory
  // exhaustion) and ends the command with a message, not an abort.
  try {
    return Dispatch(argc, argv);
  } catch (const std::bad_alloc&) {
    std::cerr << "ngf: out of memory\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "ngf: internal error: " << e.what() << "\n";
    return 3;
  } catch (...) {
    std::cerr << "ngf: internal error (unknown exception)\n";
    return 3;
  }
}

}  // namespace ngf::cli
