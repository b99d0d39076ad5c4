// Compile-time shapes of the field, shared by the public headers and the per-ISA kernels (which
// must not include Eigen, see core/kernel_simd.h): plane channels and levels, the decoder's
// layer widths and parameter layout, the tile size. Changing one of these changes the file
// formats and the kernels, which are compiled for these values.
#ifndef NGF_FIELD_LAYOUT_H_
#define NGF_FIELD_LAYOUT_H_

namespace ngf::field {

// Channels per plane texel. The fast path is compiled for this value, so FieldConfig::channels
// must equal it.
inline constexpr int kChannels = 32;
// Two levels (coarse, fine) per plane set.
inline constexpr int kLevels = 2;
// Decoder input: per level xy + xz + yz summed, levels concatenated (coarse first).
inline constexpr int kFeatureDim = kLevels * kChannels;
// Planes per level (xy, xz, yz) and per set, level-major (coarse xy, xz, yz, fine xy, xz, yz).
inline constexpr int kPlanesPerLevel = 3;
inline constexpr int kPlanesPerSet = kLevels * kPlanesPerLevel;
// Most samples one Forward/Backward call takes.
inline constexpr int kMaxTile = 128;

// The decoders' parameter layout (see Mlp): Linear(64,16)-ReLU-Linear(16,16)-ReLU-Linear(16,k)
// in one flat float array, matrices column-major [out, in]:
//   W1 16×64 at kW1Offset, b1 16 at kB1Offset, W2 16×16 at kW2Offset, b2 16 at kB2Offset,
//   W3 k×16 at kW3Offset, b3 k at kW3Offset + 16k;  W(r, c) = params[offset + c·rows + r].
struct MlpLayout {
  static constexpr int kIn = kFeatureDim;
  static constexpr int kHidden = 16;
  static constexpr int kMaxOut = 3;
  static constexpr int kW1Offset = 0;
  static constexpr int kB1Offset = kW1Offset + kHidden * kIn;
  static constexpr int kW2Offset = kB1Offset + kHidden;
  static constexpr int kB2Offset = kW2Offset + kHidden * kHidden;
  static constexpr int kW3Offset = kB2Offset + kHidden;
  static constexpr int B3Offset(int out_dim) { return kW3Offset + out_dim * kHidden; }
  static constexpr int NumParams(int out_dim) { return B3Offset(out_dim) + out_dim; }
};

}  // namespace ngf::field

#endif  // NGF_FIELD_LAYOUT_H_
