#include <iostream>

#include "ngf/bench/bench.h"
#include "ngf/cli/commands.h"
#include "ngf/core/cpu.h"

namespace ngf::cli {

int RunBenchCommand(int argc, char** argv) {
  const auto& all = bench::AllBenchmarks();
  // The benchmark's name first, then its flags: the common ones and those it declares.
  const std::string wanted = argc > 2 && argv[2][0] != '-' ? argv[2] : "";
  FlagSpecs specs = {{"quick", BoolFlag()},
                     {"threads", IntFlag(0, 256)},
                     {"objects", StringFlag()},
                     {"isa", StringFlag()}};
  for (const auto& b : all) {
    if (b.name != wanted) continue;
    for (const std::string& f : b.flags) specs.emplace(f, StringFlag());
    for (const std::string& f : b.switches) specs.emplace(f, BoolFlag());
  }
  const absl::StatusOr<Args> parsed = Args::Parse(argc, argv, 2, specs, /*max_positional=*/1);
  if (!parsed.ok()) {
    std::cerr << "ngf bench: " << parsed.status().message() << "\n";
    return 2;
  }
  const Args& args = *parsed;
  if (args.positional().empty() || args.GetBool("help")) {
    std::cout << "usage: ngf bench <name> [--quick] [--threads N] [--objects DIR] [--isa ISA]\n"
                 "                  [--key=value]\n"
                 "--isa generic|avx2|avx512 runs the kernels of that ISA (as NGF_ISA does);\n"
                 "--isa all (field, observe) runs every ISA the CPU has, in turns, and reports\n"
                 "their ratios. Every RESULT line names the isa= and cpu= it ran on.\n"
                 "benchmarks:\n";
    for (const auto& b : all) std::cout << "  " << b.name << "  " << b.summary << "\n";
    return args.GetBool("help") ? 0 : 2;
  }
  const std::string name = args.positional()[0];
  for (const auto& b : all) {
    if (b.name != name) continue;
    bench::BenchOptions opt;
    opt.quick = args.GetBool("quick");
    auto threads = args.GetInt("threads", 0);
    if (!threads.ok()) {
      std::cerr << "ngf bench: " << threads.status().message() << "\n";
      return 2;
    }
    opt.threads = static_cast<int>(*threads);
    opt.objects_dir = ResolveObjectsDir(args);
    if (args.Has("isa")) {
      const std::string isa = args.GetString("isa", "");
      if (isa == "all") {
        if (name != "field" && name != "observe") {
          std::cerr << "ngf bench " << name << ": --isa all is for the field and observe "
                    << "benchmarks; give one ISA (generic, avx2, avx512)\n";
          return 2;
        }
      } else {
        const absl::StatusOr<Isa> chosen = ParseIsa(isa);
        const absl::Status st = chosen.ok() ? SetActiveIsa(*chosen) : chosen.status();
        if (!st.ok()) {
          std::cerr << "ngf bench: --isa: " << st.message() << "\n";
          return 2;
        }
      }
    }
    for (const auto& [k, v] : args.flags()) {
      if (k != "quick" && k != "threads" && k != "objects" && k != "help" &&
          (k != "isa" || v == "all")) {
        opt.extra[k] = v;
      }
    }
    const absl::Status st = b.run(opt, std::cout);
    if (!st.ok()) {
      std::cerr << "ngf bench " << name << ": " << st.message() << "\n";
      return 1;
    }
    return 0;
  }
  std::cerr << "ngf bench: unknown benchmark '" << name << "' (ngf bench --help lists them)\n";
  return 2;
}

}  // namespace ngf::cli
