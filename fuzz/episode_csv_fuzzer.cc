// libFuzzer target: episode result CSV (active::ParseEpisodeCsv). What it accepts formats to
// CSV that parses back to the same episodes (the same text once more).
#include <cstdlib>
#include <string>

#include "ngf/active/episode_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto episodes = active::ParseEpisodeCsv(text, "fuzz.csv");
  if (!episodes.ok()) return 0;
  for (const active::EpisodeResult& e : *episodes) {
    const std::string once = active::FormatEpisodeCsv(e);
    auto back = active::ParseEpisodeCsv(once, "formatted.csv");
    if (!back.ok() || back->size() != 1) std::abort();
    const std::string twice = active::FormatEpisodeCsv((*back)[0]);
    auto again = active::ParseEpisodeCsv(twice, "formatted.csv");
    if (!again.ok() || active::FormatEpisodeCsv((*again)[0]) != twice) std::abort();
  }
  return 0;
}
