// libFuzzer target: the NPY reader (io::ParseNpy) and, for (N,17) float arrays, the grasp
// validation. An accepted array holds exactly its shape's bytes and writes back identically.
#include <cstdlib>
#include <string_view>

#include "fuzz_util.h"
#include "ngf/grasp/grasp.h"
#include "ngf/io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<io::NpyArray> a = io::ParseNpy(bytes, "fuzz.npy");
  if (!a.ok()) return 0;
  const size_t n = a->num_elements();
  const std::vector<double> values = a->ToDouble();
  if (values.size() != n) std::abort();
  if (a->shape.size() == 2 && a->shape[1] == grasp::kGraspRowLen &&
      (a->dtype == io::NpyDtype::kFloat64 || a->dtype == io::NpyDtype::kFloat32)) {
    (void)grasp::GraspGroup::FromArray(values, a->shape[0]);
  }
  const std::string path = fuzz::ScratchDir() + "/roundtrip.npy";
  if (!io::WriteNpy(path, *a).ok()) std::abort();
  absl::StatusOr<io::NpyArray> back = io::ReadNpy(path);
  if (!back.ok() || back->shape != a->shape || back->dtype != a->dtype || back->bytes != a->bytes) {
    std::abort();
  }
  return 0;
}
