// libFuzzer target: the OBJ reader (io::ParseObj). A mesh it accepts must be valid and finite
// and survive a write and read unchanged.
#include <cmath>
#include <cstdlib>
#include <string_view>

#include "fuzz_util.h"
#include "ngf/io/obj.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<TriangleMesh> mesh = io::ParseObj(text, "fuzz.obj");
  if (!mesh.ok()) return 0;
  if (!mesh->Validate().ok()) std::abort();
  for (const Vec3f& v : mesh->vertices) {
    if (!(v.cwiseAbs().maxCoeff() <= io::kMaxObjCoordinate)) std::abort();
  }
  const std::string path = fuzz::ScratchDir() + "/roundtrip.obj";
  if (!io::WriteObj(path, *mesh).ok()) std::abort();
  absl::StatusOr<TriangleMesh> back = io::ReadObj(path);
  if (!back.ok() || back->vertices != mesh->vertices || back->faces != mesh->faces) std::abort();
  return 0;
}
