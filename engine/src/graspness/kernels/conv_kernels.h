// The graspness network's convolutions (unet_runtime.h), compiled once per kernel ISA
// (ngf/core/cpu.h) and called through a table chosen at run time. Internal to the graspness
// module; plain pointers only, no Eigen (see core/kernel_simd.h).
#ifndef NGF_SRC_GRASPNESS_KERNELS_CONV_KERNELS_H_
#define NGF_SRC_GRASPNESS_KERNELS_CONV_KERNELS_H_

namespace ngf::graspness::internal {

// Outputs of a row are computed in chunks of up to kMaxConvChunk pixels: a conv row writes
// out[co][0, RoundUp(width, kMaxConvChunk)) and reads in[k][0, RoundUp(width, kMaxConvChunk)).
inline constexpr int kMaxConvChunk = 32;
// Output channels are computed in blocks of kConvCoBlock; weights and biases are padded to it.
inline constexpr int kConvCoBlock = 8;

// One output row of a convolution written as a sum over taps: for every output channel co and
// pixel x, out[co][x] = act(bias[co] + Σ_k weights[k · co_stride + co] · in[k][x]), where tap k
// is one (input channel, kernel offset) pair whose input row the caller has aligned so that
// in[k][x] is the value under output pixel x. act is ReLU when `relu`, the identity otherwise.
struct ConvRow {
  const float* const* in;  // k_count input rows
  int k_count;
  const float* weights;  // k_count × co_stride
  int co_stride;         // a multiple of kConvCoBlock, ≥ cout
  const float* bias;     // co_stride values
  int cout;
  int width;  // output pixels of the row
  bool relu;
  float* const* out;  // cout output rows
};

struct ConvKernels {
  const char* isa;
  void (*conv_row)(const ConvRow& row);
  // The network's output from the head's three logits per pixel: graspness = σ(y0),
  // objectness = σ(y2 − y1) (the softmax of the two class logits), for n pixels.
  void (*head_output)(const float* y0, const float* y1, const float* y2, int n, float* graspness,
                      float* objectness);
};

const ConvKernels& ActiveConvKernels();

}  // namespace ngf::graspness::internal

#endif  // NGF_SRC_GRASPNESS_KERNELS_CONV_KERNELS_H_
