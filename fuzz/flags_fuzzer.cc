// libFuzzer target: the CLI flag parser (cli::Args) against a table with every flag type. The
// input is the argument words separated by NUL bytes. A parse that succeeds must give every
// declared flag's value without error.
#include <cstdlib>
#include <string>
#include <vector>

#include "ngf/cli/args.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf::cli;
  static const FlagSpecs specs = {
      {"json", BoolFlag()},
      {"scene", IntFlag(0, 9999)},
      {"seed", IntFlag(-kMaxFlagInteger, kMaxFlagInteger)},
      {"voxel", NumberFlag(1e-4, 1.0)},
      {"out", StringFlag()},
      {"views", IntListFlag(0, 255, 1000)},
  };
  std::vector<std::string> words;
  if (size > 0) words.emplace_back();
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == 0) {
      words.emplace_back();
    } else {
      words.back().push_back(static_cast<char>(data[i]));
    }
  }
  auto args = Args::FromVector(words, specs, /*max_positional=*/1);
  if (!args.ok()) return 0;
  if (!args->GetInt("scene", 0).ok() || !args->GetInt("seed", 0).ok() ||
      !args->GetDouble("voxel", 0.01).ok()) {
    std::abort();
  }
  auto views = args->GetIntList("views", {});
  if (!views.ok() || views->size() > 1000) std::abort();
  for (int v : *views) {
    if (v < 0 || v > 255) std::abort();
  }
  (void)args->GetBool("json");
  (void)args->GetString("out", "");
  return 0;
}
