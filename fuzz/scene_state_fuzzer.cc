// libFuzzer target: the scene state file (scene::Scene::Parse, what Scene::Load reads). A scene
// it accepts must save again.
#include <cstdlib>
#include <string_view>

#include "fuzz_util.h"
#include "ngf/scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  // A field of at most 64 MB of planes: the fuzzer's memory limit, not the format's.
  auto scene = scene::Scene::Parse(bytes, "fuzz.ngfscene", nullptr, uint64_t{64} << 20);
  if (!scene.ok()) return 0;
  if (!(*scene)->Save(fuzz::ScratchDir() + "/resaved.ngfscene").ok()) std::abort();
  return 0;
}
