// ngf's own CPU runtime for the shipped graspness network's architecture (the U-Net of
// tools/train_graspness.py, `GraspnessFcn`): the same layers as OpenCV DNN runs, on the
// module's per-ISA convolution kernels (kernels/conv_kernels.h): at this network's small channel
// counts 3.5× faster than OpenCV DNN with the AVX-512 kernels and 2.4× with AVX2 (the generic
// SSE2 kernels are about as fast as OpenCV DNN's own AVX-512 code; RESULTS.md 2026-12-22).
// OnnxGraspnessModel uses it when an ONNX file holds that architecture and agrees with OpenCV
// DNN on a probe input; OpenCV DNN stays the runtime of every other network and the reference
// the runtime is tested against.
//
// Architecture (channel widths w0, w1, w2 read from the file; BatchNorm folded into the
// convolutions, as torch.onnx exports it):
//   e0: conv3×3(5→w0) ReLU, conv3×3(w0→w0) ReLU                       full resolution
//   e1: conv3×3/2(w0→w1) ReLU, conv3×3(w1→w1) ReLU                    1/2
//   e2: conv3×3/2(w1→w2) ReLU, conv3×3(w2→w2) ReLU, conv3×3(w2→w2) ReLU 1/4
//   d1: convT2×2/2(w2→w1), concat with e1, conv3×3(2w1→w1) ReLU      1/2
//   d0: convT2×2/2(w1→w0), concat with e0, conv3×3(2w0→w0) ReLU      full
//   head: conv1×1(w0→3); graspness σ(y0), objectness σ(y2 − y1)
//
// Thread safety: Run() may be called from several threads at once; each call takes a
// workspace (every activation plane) from the runtime's pool, reused as it is for a frame of
// the size it last ran, and parallelises every layer over rows with TBB. What is still
// allocated per call: the output planes and each task's small row-pointer and row buffers.
#ifndef NGF_SRC_GRASPNESS_UNET_RUNTIME_H_
#define NGF_SRC_GRASPNESS_UNET_RUNTIME_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/graspness/onnx_model.h"

namespace ngf::graspness::internal {

class UnetRuntime {
 public:
  // The runtime for the network in `onnx_bytes`, or NotFound (with the reason) when OpenCV
  // reads it but it is not the architecture above; InvalidArgument when OpenCV cannot read it,
  // ResourceExhausted when reading it runs out of memory (internal::ReadOnnxNet).
  static absl::StatusOr<std::unique_ptr<UnetRuntime>> FromOnnx(const std::string& onnx_bytes);
  ~UnetRuntime();

  // The network on prepared planes (kGraspnessInputChannels × H × W, row-major, H and W
  // positive multiples of 4; the caller checks the sizes).
  GraspnessNetworkOutput Run(const std::vector<float>& planes, int width, int height) const;

  // The channel widths (w0, w1, w2).
  const std::vector<int>& widths() const { return widths_; }

  struct Layer;
  struct Workspace;

 private:
  UnetRuntime();
  class WorkspacePool;
  std::vector<int> widths_;
  std::vector<std::unique_ptr<Layer>> layers_;  // e0a e0b e1a e1b e2a e2b e2c u1 d1 u0 d0 head
  std::unique_ptr<WorkspacePool> pool_;
};

}  // namespace ngf::graspness::internal

#endif  // NGF_SRC_GRASPNESS_UNET_RUNTIME_H_
