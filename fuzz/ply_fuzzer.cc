// libFuzzer target: the PLY reader (io::ParsePly). A mesh it accepts must be valid, finite and
// survive a binary write and read unchanged.
#include <cstdlib>
#include <string_view>

#include "fuzz_util.h"
#include "ngf/io/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<TriangleMesh> mesh = io::ParsePly(bytes, "fuzz.ply");
  if (!mesh.ok()) return 0;
  if (!mesh->Validate().ok()) std::abort();
  for (const Vec3f& v : mesh->vertices) {
    if (!(v.cwiseAbs().maxCoeff() <= io::kMaxPlyCoordinate)) std::abort();
  }
  // Scalar names the writer refuses (reserved or not identifiers) end the check here.
  const std::string path = fuzz::ScratchDir() + "/roundtrip.ply";
  if (!io::WritePly(path, *mesh).ok()) return 0;
  absl::StatusOr<TriangleMesh> back = io::ReadPly(path);
  if (!back.ok() || back->vertices != mesh->vertices || back->faces != mesh->faces ||
      back->normals != mesh->normals) {
    std::abort();
  }
  return 0;
}
