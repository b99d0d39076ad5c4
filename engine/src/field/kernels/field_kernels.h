// The field module's hot kernels, compiled once per kernel ISA (ngf/core/cpu.h) and called
// through tables of function pointers chosen at run time: the tiles of
// NeuralGraspnessField::Forward / Backward, FieldGradients' stamp scans and adds, the folded
// branch, and the sparse Adam updates. Internal to the field module.
//
// This header is included by the per-ISA kernel sources (field/kernels/*_kernels.cc), so it
// holds plain structs and pointers only: no Eigen, no absl, nothing with inline functions that
// the ISA copies could define differently (see core/kernel_simd.h).
//
// Layouts (the callers' buffers, shared by every ISA):
//   features  kFeatureDim × n, sample-major (sample j's 64 features at features + 64j)
//   h1, h2    16 × n, sample-major; out k × n (sample j's k outputs at out + kj)
//   planes    texel-major, kChannels floats per texel (FeaturePlanes); gradients likewise
//   decoder   the MlpLayout parameter array; its gradient in the same layout
#ifndef NGF_SRC_FIELD_KERNELS_FIELD_KERNELS_H_
#define NGF_SRC_FIELD_KERNELS_FIELD_KERNELS_H_

#include <cstddef>
#include <cstdint>

#include "ngf/field/layout.h"

namespace ngf::field::internal {

// Per-plane constants of the texel-coordinate map x = (p − min)·(N − 1)/(max − min), in double
// so the bilinear fractions are accurate to float rounding even on 210-texel planes.
struct PlaneMap {
  int axis_u, axis_v;
  double lo_u, lo_v, scale_u, scale_v, max_u, max_v;
  int width;
  uint32_t offset;
};

// Per plane and sample of a tile: set-wide texel index of the (col0, row0) corner and the
// bilinear weights of the corners (col0, row0), (col0 + 1, row0), (col0, row0 + 1),
// (col0 + 1, row0 + 1): (1 − fu)(1 − fv), fu(1 − fv), (1 − fu)fv, fu·fv with fu, fv the
// fractions along the plane's width and height.
struct TileCorners {
  alignas(64) uint32_t base[kPlanesPerSet][kMaxTile];
  alignas(64) float w[4][kPlanesPerSet][kMaxTile];
};

// The touched-texel bookkeeping of one branch's gradient accumulators (FieldGradients): texel t
// is touched this epoch iff stamp[t] == epoch; list[0, count) are the touched texels in
// first-touch order (list has one spare slot: Scatter writes it unconditionally).
struct TouchList {
  uint8_t* stamp;
  uint32_t* list;
  uint32_t count;
  uint8_t epoch;
};

// One accumulator set as the sparse optimiser reads it: texel t's kChannels gradient values at
// grad + kChannels·t are valid iff stamp[t] == epoch.
struct StampedGrad {
  const uint8_t* stamp;
  const float* grad;
  uint8_t epoch;
};

// Adam's per-step constants of one parameter group (see sparse_adam.h for the formula).
struct AdamConsts {
  float beta1, beta2, eps;
  float step_size;  // lr / (1 − β1^t)
  float sqrt_bc2;   // √(1 − β2^t)
};

// The read-only state of a folded branch (folded_branch.h) for one Evaluate.
struct FoldedView {
  const PlaneMap* maps;  // kPlanesPerSet
  const float* folded;   // 16 floats per texel
  const float* decoder;  // the MlpLayout parameters (W1 unused)
  int out_dim;           // 1 or 3
  int activation;        // 0 tanh (geometry), 1 logistic (appearance), 2 none (graspness)
};

// Entries a stamp scan may write past its last match (it stores 8 candidates at a time): an
// output buffer of a scan over m texels holds m + kScanSlack entries.
inline constexpr uint32_t kScanSlack = 8;

// Activations of the heads, by branch: tanh, logistic, identity.
enum HeadActivation : int { kTanh = 0, kLogistic = 1, kIdentity = 2 };

struct TileKernels {
  const char* isa;
  // Clamps the continuous texel coordinates of every plane to [0, N − 1] (NaN reads 0) and
  // splits them into the lower corner (at most N − 2, so the upper corner exists; at the far
  // border the fraction is 1) and the bilinear weights.
  void (*compute_corners)(const PlaneMap* maps, const double (*coord)[kMaxTile], int n,
                          TileCorners* corners);
  // features_j = Σ_level-wise Σ_plane bilinear(planes at corners_j); width: texels per plane row.
  void (*gather)(const float* planes, const int* width, int n, const TileCorners& corners,
                 float* features);
  // h1 = relu(W1 f + b1), h2 = relu(W2 h1 + b2), out = W3 h2 + b3 (pre-activation).
  void (*decoder_forward)(const float* params, int out_dim, int n, const float* features, float* h1,
                          float* h2, float* out);
  // In place on `count` floats: the head's activation.
  void (*activate)(int activation, float* y, int count);
  // dy = dL/d(pre-activation) from the post-activation y and dL/dy.
  void (*activation_grad)(int activation, const float* y, const float* g, float* dy, int count);
  // Adds dL/d(decoder parameters) into dparams and writes dL/dh2, dL/dh1, dL/df.
  void (*decoder_backward)(const float* params, float* dparams, int out_dim, int n,
                           const float* features, const float* h1, const float* h2,
                           const float* d_out, float* d_h2, float* d_h1, float* d_features);
  // Adds the bilinear share of d_features into the corner texels of `grad`, marking them in
  // `touch` (a texel's first touch in an epoch overwrites its stale accumulators).
  void (*scatter)(const int* width, int n, const TileCorners& corners, const float* d_features,
                  float* grad, TouchList* touch);
};

struct GradientKernels {
  const char* isa;
  // Writes the t < num_texels with stamp[t] == epoch, increasing, to out (room for
  // num_texels + kScanSlack); returns their count.
  uint32_t (*sorted_touched)(const uint8_t* stamp, uint32_t num_texels, uint8_t epoch,
                             uint32_t* out);
  // For i in [begin, end), t = order[i]: dst_t = (fresh[t] ? 0 : dst_t) + src_t (kChannels).
  void (*add_texels)(const uint32_t* order, uint32_t begin, uint32_t end, const uint8_t* fresh,
                     const float* src, float* dst);
};

struct FoldedKernels {
  const char* isa;
  // folded_t = W1_level(t) · planes_t for texels [begin, end); level 1 from fine_start on.
  void (*fold)(const float* w1, uint32_t fine_start, const float* planes, uint32_t begin,
               uint32_t end, float* folded);
  // The head's post-activation outputs at n points (xyz: 3 floats each, metres in W).
  void (*evaluate)(const FoldedView& view, const float* xyz, size_t n, float* out);
};

struct AdamKernels {
  const char* isa;
  // The Adam update of the texels list[0, count) (kChannels values each) of one plane set,
  // gradients at g + kChannels·t.
  void (*update_list)(const uint32_t* list, size_t count, float* p, float* m, float* v,
                      const float* g, const AdamConsts& k);
  // StepAndClear's work on texels [lo, hi): every texel touched by any of the parts, in
  // increasing order, updated with the sum of the parts' gradients (in part order; parts that
  // did not touch it add zeros).
  void (*update_range)(const StampedGrad* parts, int num_parts, uint32_t lo, uint32_t hi, float* p,
                       float* m, float* v, const AdamConsts& k);
};

// The active ISA's tables (ngf::ActiveIsa()).
const TileKernels& ActiveTileKernels();
const GradientKernels& ActiveGradientKernels();
const FoldedKernels& ActiveFoldedKernels();
const AdamKernels& ActiveAdamKernels();

}  // namespace ngf::field::internal

#endif  // NGF_SRC_FIELD_KERNELS_FIELD_KERNELS_H_
