#include "testing/cli_runner.h"

#include <iostream>
#include <sstream>

namespace ngf::testing {

CliResult RunCli(int (*command)(int, char**), std::vector<std::string> words) {
  words.insert(words.begin(), "ngf");
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  std::ostringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  CliResult r;
  r.code = command(static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

}  // namespace ngf::testing
