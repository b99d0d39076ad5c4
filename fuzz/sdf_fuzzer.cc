// libFuzzer target: SDFGen .sdf text (io::ParseSdf). A grid it accepts must validate and
// survive a write and read unchanged once its numbers are rounded as the file stores them.
#include <cstdlib>
#include <string_view>

#include "ngf/io/sdf_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<SdfGrid> grid = io::ParseSdf(text, "fuzz.sdf");
  if (!grid.ok()) return 0;
  if (!grid->Validate().ok()) std::abort();
  SdfGrid rounded = *grid;
  for (int a = 0; a < 3; ++a) rounded.origin[a] = RoundToSdfText(rounded.origin[a]);
  rounded.dx = RoundToSdfText(rounded.dx);
  for (double& v : rounded.values) v = RoundToSdfText(v);
  if (!(rounded.dx > 0)) return 0;  // a positive dx may round to 0 only below 1e-308
  absl::StatusOr<SdfGrid> back = io::ParseSdf(io::FormatSdf(rounded), "formatted.sdf");
  if (!back.ok() || back->dims != rounded.dims || back->origin != rounded.origin ||
      back->dx != rounded.dx || back->values != rounded.values) {
    std::abort();
  }
  return 0;
}
