// PNG images through OpenCV imgcodecs.
// - Depth: 16-bit single-channel PNG in millimetres (0 = invalid), the
//   GraspNet-1Billion and RealSense convention; in memory float metres.
//   Writing rounds to the nearest mm; depths ≥ 65.535 m or non-finite are
//   stored as 0 (invalid).
// - Colour: 8-bit 3-channel PNG; RGB in memory (ColorImage), BGR on disk as
//   OpenCV writes it, so files open correctly in any viewer.
// - Label: 8-bit single-channel PNG (GraspNet: 0 background, id+1 objects).
// - Float images (graspness, weights): 8-bit colour-mapped PNG, for viewing only.
// Readers accept only their own kind (a 3- or 4-channel 8-bit PNG for colour,
// alpha dropped); errors name the path and what was found (missing file,
// undecodable data, wrong bit depth or channel count). The PNG header's size is
// checked before decoding: at most 2^26 pixels (8192 × 8192), so neither a
// forged header nor a small file inflating to gigabytes allocates. Decode*Png
// take the bytes of a PNG held in memory (a client upload); `name` stands for
// the file in errors. Writers fail when the
// image is empty, has the wrong channel count or the directory is missing.
#ifndef NGF_IO_IMAGE_IO_H_
#define NGF_IO_IMAGE_IO_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "ngf/core/image.h"

namespace ngf::io {

absl::Status WriteDepthPng(const std::string& path, const DepthImage& depth_m);
absl::StatusOr<DepthImage> ReadDepthPng(const std::string& path);
absl::StatusOr<DepthImage> DecodeDepthPng(std::string_view png, const std::string& name);
// The PNG bytes WriteDepthPng writes (compression level 1).
absl::StatusOr<std::string> EncodeDepthPng(const DepthImage& depth_m);

// 16-bit single-channel PNG of raw values, no unit conversion (ngf's own files: the scene
// state's keyframe depth and graspness). Decode accepts only a 16-bit single-channel PNG.
absl::StatusOr<std::string> EncodeU16Png(const Image<uint16_t>& image);
absl::StatusOr<Image<uint16_t>> DecodeU16Png(std::string_view png, const std::string& name);

absl::Status WriteColorPng(const std::string& path, const ColorImage& rgb);
absl::StatusOr<ColorImage> ReadColorPng(const std::string& path);
absl::StatusOr<ColorImage> DecodeColorPng(std::string_view png, const std::string& name);
absl::StatusOr<std::string> EncodeColorPng(const ColorImage& rgb);

absl::Status WriteLabelPng(const std::string& path, const LabelImage& labels);
absl::StatusOr<LabelImage> ReadLabelPng(const std::string& path);
absl::StatusOr<LabelImage> DecodeLabelPng(std::string_view png, const std::string& name);

// Writes a float image in [lo, hi] as an 8-bit colour-mapped PNG (turbo-like
// map; values outside are clamped; non-finite pixels black). For viewing.
absl::Status WriteFloatColormapPng(const std::string& path, const FloatImage& image, float lo,
                                   float hi);

}  // namespace ngf::io

#endif  // NGF_IO_IMAGE_IO_H_
