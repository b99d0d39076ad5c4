// Runs an `ngf` subcommand in-process with captured stdout and stderr.
#ifndef NGF_TESTING_CLI_RUNNER_H_
#define NGF_TESTING_CLI_RUNNER_H_

#include <string>
#include <vector>

namespace ngf::testing {

struct CliResult {
  int code = 0;
  std::string out, err;
};

// Calls command(argc, argv) with argv = {"ngf", <words>...}.
CliResult RunCli(int (*command)(int, char**), std::vector<std::string> words);

}  // namespace ngf::testing

#endif  // NGF_TESTING_CLI_RUNNER_H_
