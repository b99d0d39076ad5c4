// The `ngf` command-line tool: subcommand dispatch. Each subcommand returns a
// process exit code (0 ok, 1 runtime error, 2 usage error) and prints errors
// to stderr as "ngf <command>: <message>".
#ifndef NGF_CLI_COMMANDS_H_
#define NGF_CLI_COMMANDS_H_

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "ngf/cli/args.h"

namespace ngf::cli {

int Main(int argc, char** argv);

// The shared/data/objects folder: --objects flag, else $NGF_OBJECTS_DIR, else
// $NGF_SHARED_DIR/data/objects, else the path configured at build time.
std::string ResolveObjectsDir(const Args& args);

// Prints "ngf <command>: <message>" to stderr and returns the exit code: 2 for a usage error
// (InvalidArgument, OutOfRange), 1 otherwise.
int FailCommand(std::string_view command, const absl::Status& st);

// Subcommands (one file each under clients/cpp/src/).
int RunSimCommand(int argc, char** argv);          // ngf sim scene|render|export-graspnet
int RunBenchCommand(int argc, char** argv);        // ngf bench <name>
int RunDemoCommand(int argc, char** argv);         // ngf demo
int RunLabelsCommand(int argc, char** argv);       // ngf labels
int RunDatasetCommand(int argc, char** argv);      // ngf dataset
int RunDetectCommand(int argc, char** argv);       // ngf detect
int RunMapCommand(int argc, char** argv);          // ngf map
int RunEvalCommand(int argc, char** argv);         // ngf eval
int RunPlanCommand(int argc, char** argv);         // ngf plan
int RunServeCommand(int argc, char** argv);        // ngf serve (= ngf-server)
int RunSceneCommand(int argc, char** argv);        // ngf scene <verb> --server ADDR
int RunActiveGraspCommand(int argc, char** argv);  // ngf active-grasp

}  // namespace ngf::cli

#endif  // NGF_CLI_COMMANDS_H_
