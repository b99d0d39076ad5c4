#include "ngf/io/image_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "absl/strings/str_cat.h"
#include "ngf/core/colormap.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"

namespace ngf::io {
namespace {

std::string DescribeMat(const cv::Mat& m) {
  int bits = 0;
  switch (m.depth()) {
    case CV_8U:
    case CV_8S:
      bits = 8;
      break;
    case CV_16U:
    case CV_16S:
    case CV_16F:
      bits = 16;
      break;
    case CV_32S:
    case CV_32F:
      bits = 32;
      break;
    case CV_64F:
      bits = 64;
      break;
  }
  return absl::StrCat(bits, "-bit ", m.channels(), "-channel");
}

// The largest image ngf decodes: 2^26 pixels, 8192 × 8192 (a RealSense frame is 1280 × 720, a
// Kinect one 1920 × 1080). A PNG's header is read before decoding, so a forged size cannot
// allocate, and a small file that inflates to gigabytes is refused.
constexpr uint64_t kMaxImagePixels = uint64_t{1} << 26;
constexpr uint64_t kMaxImageFileBytes = uint64_t{1} << 30;

// Width and height from a PNG's IHDR chunk (big-endian at bytes 16 and 20).
absl::Status CheckPngHeader(const std::string& path, std::string_view data) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (data.size() < 24 || std::memcmp(data.data(), kSignature, 8) != 0 ||
      std::memcmp(data.data() + 12, "IHDR", 4) != 0) {
    return DataLoss(path, ": not a PNG file (", data.size(), " bytes, no PNG signature/IHDR)");
  }
  auto be32 = [&](size_t o) {
    const auto* b = reinterpret_cast<const unsigned char*>(data.data() + o);
    return (uint32_t{b[0]} << 24) | (uint32_t{b[1]} << 16) | (uint32_t{b[2]} << 8) | b[3];
  };
  const uint64_t w = be32(16), h = be32(20);
  if (w == 0 || h == 0 || w * h > kMaxImagePixels) {
    return InvalidArgument(path, ": PNG size ", w, "x", h, " is outside 1 .. ", kMaxImagePixels,
                           " pixels");
  }
  return absl::OkStatus();
}

// Decodes PNG bytes unchanged; errors name `path`.
absl::StatusOr<cv::Mat> DecodeUnchanged(std::string_view data, const std::string& path) {
  NGF_RETURN_IF_ERROR(CheckPngHeader(path, data));
  cv::Mat m;
  try {
    const cv::Mat buf(1, static_cast<int>(data.size()), CV_8U, const_cast<char*>(data.data()));
    m = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return DataLoss(path, ": cannot decode image: ", e.what());
  }
  if (m.empty()) return DataLoss(path, ": cannot decode image (corrupt PNG)");
  return m;
}

// Encodes in memory, then writes atomically (a failed write leaves the old file).
absl::StatusOr<std::string> EncodePng(const cv::Mat& m, const std::string& path) {
  std::vector<uchar> png;
  bool ok = false;
  try {
    ok = cv::imencode(".png", m, png, {cv::IMWRITE_PNG_COMPRESSION, 1});
  } catch (const cv::Exception& e) {
    return Internal(path, ": cannot encode PNG: ", e.what());
  }
  if (!ok) return Internal(path, ": cannot encode PNG (OpenCV imencode failed)");
  return std::string(reinterpret_cast<const char*>(png.data()), png.size());
}

absl::Status WritePng(const std::string& path, const cv::Mat& m) {
  NGF_ASSIGN_OR_RETURN(const std::string png, EncodePng(m, path));
  return WriteFileAtomic(path, png);
}

template <typename T>
absl::Status CheckImage(const Image<T>& image, int channels, const std::string& path,
                        const char* what) {
  if (image.empty()) return InvalidArgument(path, ": ", what, " image is empty");
  if (image.channels() != channels) {
    return InvalidArgument(path, ": ", what, " image must have ", channels, " channel(s), has ",
                           image.channels());
  }
  return absl::OkStatus();
}

uint16_t DepthToMillimetres(float d) {
  if (!std::isfinite(d) || !(d > 0.0f) || d >= 65.535f) return 0;
  const long mm = std::lround(static_cast<double>(d) * 1000.0);
  return static_cast<uint16_t>(std::min<long>(mm, 65535));
}

}  // namespace

cv::Mat DepthMillimetres(const DepthImage& depth_m) {
  cv::Mat m(depth_m.height(), depth_m.width(), CV_16UC1);
  for (int v = 0; v < depth_m.height(); ++v) {
    const float* src = depth_m.row(v);
    uint16_t* dst = m.ptr<uint16_t>(v);
    for (int u = 0; u < depth_m.width(); ++u) dst[u] = DepthToMillimetres(src[u]);
  }
  return m;
}

absl::Status WriteDepthPng(const std::string& path, const DepthImage& depth_m) {
  NGF_RETURN_IF_ERROR(CheckImage(depth_m, 1, path, "depth"));
  return WritePng(path, DepthMillimetres(depth_m));
}

absl::StatusOr<std::string> EncodeDepthPng(const DepthImage& depth_m) {
  NGF_RETURN_IF_ERROR(CheckImage(depth_m, 1, "depth", "depth"));
  return EncodePng(DepthMillimetres(depth_m), "depth");
}

absl::StatusOr<DepthImage> ReadDepthPng(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string data, ReadFile(path, kMaxImageFileBytes));
  return DecodeDepthPng(data, path);
}

absl::StatusOr<DepthImage> DecodeDepthPng(std::string_view png, const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const cv::Mat m, DecodeUnchanged(png, path));
  if (m.depth() != CV_16U || m.channels() != 1) {
    return InvalidArgument(path,
                           ": expected a 16-bit single-channel depth PNG (millimetres), "
                           "found ",
                           DescribeMat(m));
  }
  DepthImage depth(m.cols, m.rows, 1);
  for (int v = 0; v < m.rows; ++v) {
    const uint16_t* src = m.ptr<uint16_t>(v);
    float* dst = depth.row(v);
    for (int u = 0; u < m.cols; ++u) dst[u] = static_cast<float>(src[u]) / 1000.0f;
  }
  return depth;
}

absl::StatusOr<std::string> EncodeU16Png(const Image<uint16_t>& image) {
  NGF_RETURN_IF_ERROR(CheckImage(image, 1, "16-bit", "16-bit"));
  const cv::Mat m(image.height(), image.width(), CV_16UC1, const_cast<uint16_t*>(image.data()));
  return EncodePng(m, "16-bit image");
}

absl::StatusOr<Image<uint16_t>> DecodeU16Png(std::string_view png, const std::string& name) {
  NGF_ASSIGN_OR_RETURN(const cv::Mat m, DecodeUnchanged(png, name));
  if (m.depth() != CV_16U || m.channels() != 1) {
    return InvalidArgument(name, ": expected a 16-bit single-channel PNG, found ", DescribeMat(m));
  }
  Image<uint16_t> image(m.cols, m.rows, 1);
  for (int v = 0; v < m.rows; ++v) {
    std::memcpy(image.row(v), m.ptr<uint16_t>(v), m.cols * sizeof(uint16_t));
  }
  return image;
}

cv::Mat Bgr(const ColorImage& rgb) {
  const cv::Mat src(rgb.height(), rgb.width(), CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(src, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

absl::Status WriteColorPng(const std::string& path, const ColorImage& rgb) {
  NGF_RETURN_IF_ERROR(CheckImage(rgb, 3, path, "colour"));
  return WritePng(path, Bgr(rgb));
}

absl::StatusOr<std::string> EncodeColorPng(const ColorImage& rgb) {
  NGF_RETURN_IF_ERROR(CheckImage(rgb, 3, "colour", "colour"));
  return EncodePng(Bgr(rgb), "colour");
}

absl::StatusOr<ColorImage> ReadColorPng(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string data, ReadFile(path, kMaxImageFileBytes));
  return DecodeColorPng(data, path);
}

absl::StatusOr<ColorImage> DecodeColorPng(std::string_view png, const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const cv::Mat m, DecodeUnchanged(png, path));
  if (m.depth() != CV_8U || (m.channels() != 3 && m.channels() != 4)) {
    return InvalidArgument(path, ": expected an 8-bit 3-channel colour PNG, found ",
                           DescribeMat(m));
  }
  ColorImage rgb(m.cols, m.rows, 3);
  cv::Mat dst(m.rows, m.cols, CV_8UC3, rgb.data());
  cv::cvtColor(m, dst, m.channels() == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
  return rgb;
}

absl::Status WriteLabelPng(const std::string& path, const LabelImage& labels) {
  NGF_RETURN_IF_ERROR(CheckImage(labels, 1, path, "label"));
  const cv::Mat m(labels.height(), labels.width(), CV_8UC1, const_cast<uint8_t*>(labels.data()));
  return WritePng(path, m);
}

absl::StatusOr<LabelImage> ReadLabelPng(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string data, ReadFile(path, kMaxImageFileBytes));
  return DecodeLabelPng(data, path);
}

absl::StatusOr<LabelImage> DecodeLabelPng(std::string_view png, const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const cv::Mat m, DecodeUnchanged(png, path));
  if (m.depth() != CV_8U || m.channels() != 1) {
    return InvalidArgument(path, ": expected an 8-bit single-channel label PNG, found ",
                           DescribeMat(m));
  }
  LabelImage labels(m.cols, m.rows, 1);
  for (int v = 0; v < m.rows; ++v) std::memcpy(labels.row(v), m.ptr<uint8_t>(v), m.cols);
  return labels;
}

absl::Status WriteFloatColormapPng(const std::string& path, const FloatImage& image, float lo,
                                   float hi) {
  NGF_RETURN_IF_ERROR(CheckImage(image, 1, path, "float"));
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi)) {
    return InvalidArgument(path, ": colour map range must be finite with lo < hi, got [", lo, ", ",
                           hi, "]");
  }
  cv::Mat bgr(image.height(), image.width(), CV_8UC3);
  const float scale = 1.0f / (hi - lo);
  for (int v = 0; v < image.height(); ++v) {
    const float* src = image.row(v);
    uint8_t* dst = bgr.ptr<uint8_t>(v);
    for (int u = 0; u < image.width(); ++u) {
      const Rgb8 c = std::isfinite(src[u]) ? TurboColor((src[u] - lo) * scale) : Rgb8{0, 0, 0};
      dst[3 * u + 0] = c.b;
      dst[3 * u + 1] = c.g;
      dst[3 * u + 2] = c.r;
    }
  }
  return WritePng(path, bgr);
}

}  // namespace ngf::io
