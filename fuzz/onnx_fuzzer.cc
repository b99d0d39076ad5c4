// libFuzzer target: a user's ONNX graspness network (graspness::OnnxGraspnessModel::Load —
// OpenCV DNN's importer, the input/output contract checks, ngf's runtime's architecture check
// and its load-time probe against OpenCV), then one prediction on a small synthetic frame. An
// accepted model gives an image of the frame's size or an error, never a crash.
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_util.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/graspness/onnx_model.h"

namespace {

// 64 × 48 pixels looking down at a table 0.5 m away with a 2 cm step on it.
ngf::RgbdFrame TestFrame() {
  using namespace ngf;
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics{64, 48, 60.0, 60.0, 31.5, 23.5};
  f.T_W_C = LookAt(Vec3d(0.0, 0.0, 0.5), Vec3d(0.0, 0.0, 0.0));
  f.depth_m = DepthImage(64, 48, 1, 0.5f);
  for (int v = 10; v < 30; ++v) {
    for (int u = 20; u < 44; ++u) f.depth_m.at(u, v) = 0.48f;
  }
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  static const RgbdFrame frame = TestFrame();
  const std::string path = fuzz::ScratchDir() + "/model.onnx";
  fuzz::WriteScratchFile(path, std::string_view(reinterpret_cast<const char*>(data), size));
  absl::StatusOr<std::unique_ptr<graspness::OnnxGraspnessModel>> model =
      graspness::OnnxGraspnessModel::Load(path);
  if (!model.ok()) return 0;
  absl::StatusOr<FloatImage> g = (*model)->Predict(frame);
  if (g.ok() && (g->width() != frame.depth_m.width() || g->height() != frame.depth_m.height())) {
    std::abort();
  }
  return 0;
}
