// The learned view-graspness model (DESIGN §5, issue 12): an ONNX network run with OpenCV DNN on
// the CPU. The default model of a real robot: the shipped models/graspness_fcn.onnx
// (tools/train_graspness.py; its model card is models/README.md), or a user's own network with
// the same contract.
//
// Contract of the ONNX file:
//   input   1 × kGraspnessInputChannels × H × W float32, the planes of PrepareGraspnessInput
//           (model_input.h), for any H, W that are multiples of 4;
//   output  1 × 2 × H × W float32: channel 0 graspness in [0, 1], channel 1 objectness
//           probability.
// Predict() runs the network at the working resolution it was trained at: a frame wider than
// 1.5 × working_width is first decimated by f = round(width / working_width) (DecimateFrame:
// the pixel nearest each f × f block's centre, with its own ray), and the output is upsampled
// back by nearest pixel. It prepares the input exactly
// as the training data was prepared (PrepareGraspnessInput), zero-pads it to a multiple of 4
// (zero is "no depth" in every channel) and crops the output back. The reported graspness is
// channel 0 where the objectness is ≥ objectness_threshold and the pixel has depth, 0 elsewhere.
//
// Runtime: for the shipped architecture ngf's own convolution kernels (graspness/unet_runtime.h,
// one copy per kernel ISA) run the network, 3.5× faster than OpenCV DNN with AVX-512 and 2.4×
// with AVX2 at its small channel counts; any other network runs on OpenCV DNN (config.runtime).
//
// Thread safety: Predict() may be called from several threads at once (concurrent scenes). A
// cv::dnn::Net is not re-entrant, so the model keeps a pool of networks built from the same
// bytes, up to max_networks; a caller waits for a free one beyond that. Each network keeps the
// input shape it last ran, and a caller is given one of its frame's shape when there is one (a
// shape change re-plans the network).
#ifndef NGF_GRASPNESS_ONNX_MODEL_H_
#define NGF_GRASPNESS_ONNX_MODEL_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/graspness/graspness_model.h"

namespace ngf::graspness {

namespace internal {
class UnetRuntime;
}  // namespace internal

// What runs the network.
enum class GraspnessRuntime {
  // ngf's own kernels when the file holds the shipped network's architecture (the U-Net of
  // tools/train_graspness.py) and they agree with OpenCV DNN within 1e-4 on a probe input at
  // load time; OpenCV DNN otherwise.
  kAuto,
  kOpenCv,  // always OpenCV DNN
};

struct OnnxGraspnessConfig {
  double objectness_threshold = 0.5;  // in [0, 1]
  GraspnessRuntime runtime = GraspnessRuntime::kAuto;
  int max_networks = 0;     // pool size limit; 0 = the number of hardware threads
  int working_width = 320;  // the training resolution's width; 0 = always native

  // InvalidArgument naming the field for an out-of-range value.
  absl::Status Validate() const;
};

// The network's output at one input: 2 planes (graspness, objectness), each H × W, row-major.
struct GraspnessNetworkOutput {
  int width = 0;
  int height = 0;
  std::vector<float> graspness;
  std::vector<float> objectness;
};

class OnnxGraspnessModel : public GraspnessModel {
 public:
  // Reads and checks the network at `path`: NotFound / InvalidArgument naming the file when it
  // is missing, is not an ONNX network OpenCV can read, or does not keep the contract (it is run
  // once on a 16 × 16 zero input, and must accept kGraspnessInputChannels channels and give
  // 1 × 2 × 16 × 16).
  static absl::StatusOr<std::unique_ptr<OnnxGraspnessModel>> Load(
      const std::string& path, const OnnxGraspnessConfig& config = {});
  ~OnnxGraspnessModel() override;

  // Graspness of every pixel of `frame`; the errors of PrepareGraspnessInput, and
  // InvalidArgument naming the file when OpenCV fails on this input.
  absl::StatusOr<FloatImage> Predict(const RgbdFrame& frame) const override;

  // The raw network on prepared planes (C × H × W, H and W multiples of 4), for tests and
  // tools: InvalidArgument for a wrong size.
  absl::StatusOr<GraspnessNetworkOutput> Run(const std::vector<float>& planes, int width,
                                             int height) const;

  std::string name() const override { return "onnx"; }
  // "ngf" (ngf's kernels, see GraspnessRuntime::kAuto) or "opencv".
  std::string runtime() const;
  const std::string& path() const { return path_; }
  // Networks built so far (≤ the pool limit); for tests.
  int networks_built() const;

 private:
  class Pool;
  // Predict at the frame's own resolution.
  absl::StatusOr<FloatImage> PredictNative(const RgbdFrame& frame) const;
  OnnxGraspnessModel(std::string path, const OnnxGraspnessConfig& config,
                     std::unique_ptr<Pool> pool);
  std::string path_;
  OnnxGraspnessConfig config_;
  std::unique_ptr<Pool> pool_;
  std::unique_ptr<internal::UnetRuntime> native_;  // null: OpenCV DNN runs every input
};

// The shipped model's path: $NGF_MODEL_DIR/graspness_fcn.onnx when NGF_MODEL_DIR is set, else
// the models/ folder of the source tree this binary was built from.
std::string DefaultGraspnessModelPath();

}  // namespace ngf::graspness

#endif  // NGF_GRASPNESS_ONNX_MODEL_H_
