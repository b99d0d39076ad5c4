// libFuzzer target: PNG decoding for depth, colour, label and raw 16-bit images
// (io::Decode*Png). The first
// byte picks the reader; the rest is the PNG.
#include <cstdlib>
#include <string_view>

#include "ngf/io/image_io.h"

namespace {

template <typename T>
void Check(const absl::StatusOr<T>& image, int channels) {
  if (!image.ok()) return;
  if (image->empty() || image->channels() != channels ||
      uint64_t(image->width()) * image->height() > (uint64_t{1} << 26)) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  if (size < 1) return 0;
  const std::string_view png(reinterpret_cast<const char*>(data + 1), size - 1);
  switch (data[0] % 4) {
    case 0:
      Check(io::DecodeDepthPng(png, "fuzz_depth.png"), 1);
      break;
    case 1:
      Check(io::DecodeColorPng(png, "fuzz_rgb.png"), 3);
      break;
    case 2:
      Check(io::DecodeLabelPng(png, "fuzz_label.png"), 1);
      break;
    default:
      Check(io::DecodeU16Png(png, "fuzz_u16.png"), 1);
  }
  return 0;
}
