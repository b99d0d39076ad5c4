// libFuzzer target: the grasp label caches (grasp::ParseObjectGraspLabels and
// ParseSceneCollisionLabels). The first byte picks the reader and whether the checksum trailer
// is fixed up (bit 1) so that mutations reach the parser behind it.
#include <cstdlib>
#include <string>

#include "ngf/core/checksum.h"
#include "ngf/grasp/grasp_labels.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  if (size < 1) return 0;
  std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  if (data[0] & 2) {
    const uint64_t sum = Fnv1a64(bytes.data(), bytes.size());
    bytes.append(reinterpret_cast<const char*>(&sum), sizeof(sum));
  }
  if (data[0] & 1) {
    auto c = grasp::ParseSceneCollisionLabels(bytes, "fuzz.ncl");
    (void)c;
  } else {
    auto l = grasp::ParseObjectGraspLabels(bytes, "fuzz.ngl");
    if (l.ok() && l->labels.size() != l->points.size() * grasp::kNumGraspsPerPoint) std::abort();
  }
  return 0;
}
