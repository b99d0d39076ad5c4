// libFuzzer target: GraspNet annotation XML (io::ParseAnnotationXml over tinyxml2). What parses
// must format and parse back to the same objects.
#include <cstdlib>
#include <string_view>

#include "ngf/io/graspnet_scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string_view xml(reinterpret_cast<const char*>(data), size);
  auto objects = io::ParseAnnotationXml(xml, "fuzz.xml");
  if (!objects.ok()) return 0;
  auto back = io::ParseAnnotationXml(io::FormatAnnotationXml(*objects), "formatted.xml");
  if (!back.ok() || back->size() != objects->size()) std::abort();
  for (size_t i = 0; i < back->size(); ++i) {
    const io::GraspNetObjectPose &a = (*objects)[i], &b = (*back)[i];
    if (a.object_id != b.object_id || a.name != b.name || a.path != b.path ||
        !(a.T_C_O.MaxAbsDiff(b.T_C_O) < 1e-6)) {
      std::abort();
    }
  }
  return 0;
}
