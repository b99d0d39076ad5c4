// libFuzzer target: the JSON parser (io::Json::Parse over nlohmann-json) and objects.json
// validation (sim::ObjectLibrary::Load, meshes not loaded). What parses must dump and parse back
// to an equal value.
#include <cstdlib>
#include <string_view>

#include "fuzz_util.h"
#include "ngf/io/json.h"
#include "ngf/sim/object_library.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<io::Json> j = io::Json::Parse(text);
  if (!j.ok()) return 0;
  for (int indent : {-1, 2}) {
    absl::StatusOr<io::Json> back = io::Json::Parse(j->Dump(indent));
    if (!back.ok() || !(*back == *j)) std::abort();
  }
  if (j->Find("objects") != nullptr) {
    fuzz::WriteScratchFile(fuzz::ScratchDir() + "/objects.json", text);
    auto lib = sim::ObjectLibrary::Load(fuzz::ScratchDir());
    if (lib.ok()) {
      for (const sim::ObjectInfo& o : (*lib)->objects()) {
        if (o.name.empty() || o.name.find('/') != std::string::npos || o.name == "..") {
          std::abort();
        }
      }
    }
  }
  return 0;
}
