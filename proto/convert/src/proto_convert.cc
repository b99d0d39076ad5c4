#include "ngf/api/proto_convert.h"

#include <Eigen/SVD>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"

namespace ngf::api {
namespace {

constexpr uint32_t kMaxSide = 8192;

absl::Status Bad(absl::string_view field, const auto&... what) {
  return absl::InvalidArgumentError(absl::StrCat(field, ": ", what...));
}

// Dimensions of a baseline or progressive JPEG from its first SOF marker, without decoding.
absl::Status JpegSize(absl::string_view b, absl::string_view field, int* width, int* height) {
  const auto u8 = [&](size_t i) { return static_cast<uint8_t>(b[i]); };
  if (b.size() < 4 || u8(0) != 0xFF || u8(1) != 0xD8) return Bad(field, "not a JPEG (no SOI)");
  size_t i = 2;
  while (i + 4 <= b.size()) {
    if (u8(i) != 0xFF) return Bad(field, "corrupt JPEG: no marker at byte ", i);
    const uint8_t marker = u8(i + 1);
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    const size_t length = (static_cast<size_t>(u8(i + 2)) << 8) | u8(i + 3);
    if (length < 2 || i + 2 + length > b.size()) {
      return Bad(field, "corrupt JPEG: segment length ", length, " at byte ", i);
    }
    const bool sof =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (length < 7) return Bad(field, "corrupt JPEG: SOF segment of ", length, " bytes");
      *height = (u8(i + 5) << 8) | u8(i + 6);
      *width = (u8(i + 7) << 8) | u8(i + 8);
      return absl::OkStatus();
    }
    if (marker == 0xDA || marker == 0xD9) break;  // scan data before any frame header
    i += 2 + length;
  }
  return Bad(field, "corrupt JPEG: no frame header");
}

absl::StatusOr<ColorImage> DecodeJpeg(const std::string& bytes, const CameraIntrinsics& K,
                                      absl::string_view field) {
  int w = 0, h = 0;
  NGF_RETURN_IF_ERROR(JpegSize(bytes, field, &w, &h));
  if (w != K.width || h != K.height) {
    return Bad(field, "JPEG is ", w, "x", h, ", the intrinsics say ", K.width, "x", K.height);
  }
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(raw, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return Bad(field, "undecodable JPEG (", e.what(), ")");
  }
  if (bgr.empty() || bgr.cols != w || bgr.rows != h || bgr.type() != CV_8UC3) {
    return Bad(field, "undecodable JPEG");
  }
  ColorImage rgb(w, h, 3);
  for (int v = 0; v < h; ++v) {
    const uint8_t* src = bgr.ptr<uint8_t>(v);
    uint8_t* dst = rgb.row(v);
    for (int u = 0; u < w; ++u) {
      dst[3 * u] = src[3 * u + 2];
      dst[3 * u + 1] = src[3 * u + 1];
      dst[3 * u + 2] = src[3 * u];
    }
  }
  return rgb;
}

absl::Status CheckRawSize(const std::string& data, const CameraIntrinsics& K, int bytes_per_pixel,
                          absl::string_view field) {
  const uint64_t want = static_cast<uint64_t>(K.width) * K.height * bytes_per_pixel;
  if (data.size() != want) {
    return Bad(field, "holds ", data.size(), " bytes, ", K.width, "x", K.height, "x",
               bytes_per_pixel, " needs ", want);
  }
  return absl::OkStatus();
}

absl::Status CheckSize(uint32_t w, uint32_t h, const CameraIntrinsics& K, absl::string_view field) {
  if (w != static_cast<uint32_t>(K.width) || h != static_cast<uint32_t>(K.height)) {
    return Bad(field, "is ", w, "x", h, ", the intrinsics say ", K.width, "x", K.height);
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<SE3> FromProto(const v1::Transform& t, absl::string_view field) {
  if (t.matrix_size() != 16) {
    return Bad(field, "needs 16 values (4x4 row-major), got ", t.matrix_size());
  }
  Mat4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = t.matrix(4 * r + c);
  }
  auto T = SE3::FromMatrix(m);
  if (!T.ok()) return Bad(field, T.status().message());
  return *T;
}

void ToProto(const SE3& T, v1::Transform* out) {
  const Mat4d m = T.matrix();
  out->clear_matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out->add_matrix(m(r, c));
  }
}

absl::StatusOr<CameraIntrinsics> FromProto(const v1::Intrinsics& k, absl::string_view field,
                                           const FrameLimits& limits) {
  if (k.width() < 1 || k.width() > kMaxSide)
    return Bad(field, "width ", k.width(), " not in [1, 8192]");
  if (k.height() < 1 || k.height() > kMaxSide) {
    return Bad(field, "height ", k.height(), " not in [1, 8192]");
  }
  const int64_t pixels = static_cast<int64_t>(k.width()) * k.height();
  if (pixels > limits.max_pixels) {
    return absl::ResourceExhaustedError(absl::StrCat(field, ": ", k.width(), "x", k.height(),
                                                     " is over the server's limit of ",
                                                     limits.max_pixels, " pixels"));
  }
  CameraIntrinsics K;
  K.width = static_cast<int>(k.width());
  K.height = static_cast<int>(k.height());
  K.fx = k.fx();
  K.fy = k.fy();
  K.cx = k.cx();
  K.cy = k.cy();
  if (auto s = K.Validate(); !s.ok()) return Bad(field, s.message());
  return K;
}

void ToProto(const CameraIntrinsics& K, v1::Intrinsics* out) {
  out->set_width(static_cast<uint32_t>(K.width));
  out->set_height(static_cast<uint32_t>(K.height));
  out->set_fx(K.fx);
  out->set_fy(K.fy);
  out->set_cx(K.cx);
  out->set_cy(K.cy);
}

absl::StatusOr<Bounds3f> FromProto(const v1::Bounds& b, absl::string_view field) {
  const double lo[3] = {b.min_x(), b.min_y(), b.min_z()};
  const double hi[3] = {b.max_x(), b.max_y(), b.max_z()};
  const char* axis = "xyz";
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(lo[i]) || !std::isfinite(hi[i]) || !(lo[i] < hi[i]) ||
        hi[i] - lo[i] > 10.0 || std::abs(lo[i]) > 100 || std::abs(hi[i]) > 100) {
      return Bad(field, std::string(1, axis[i]), " range [", lo[i], ", ", hi[i],
                 "] must be finite, min < max, at most 10 m wide and within ±100 m");
    }
  }
  return Bounds3f(Vec3f(lo[0], lo[1], lo[2]), Vec3f(hi[0], hi[1], hi[2]));
}

void ToProto(const Bounds3f& b, v1::Bounds* out) {
  out->set_min_x(b.min.x());
  out->set_min_y(b.min.y());
  out->set_min_z(b.min.z());
  out->set_max_x(b.max.x());
  out->set_max_y(b.max.y());
  out->set_max_z(b.max.z());
}

absl::StatusOr<DepthImage> DecodeDepth(const v1::DepthImage& d, const CameraIntrinsics& K,
                                       absl::string_view field) {
  NGF_RETURN_IF_ERROR(CheckSize(d.width(), d.height(), K, field));
  const double scale = d.depth_scale_m() == 0 ? 0.001 : d.depth_scale_m();
  if (d.encoding() != v1::DEPTH_RAW_F32 && (!std::isfinite(scale) || scale <= 0 || scale > 1)) {
    return Bad(field, "depth_scale_m ", d.depth_scale_m(), " not in (0, 1]");
  }
  DepthImage depth(K.width, K.height);
  float* out = depth.data();
  const size_t n = depth.num_pixels();
  switch (d.encoding()) {
    case v1::DEPTH_RAW_Z16: {
      NGF_RETURN_IF_ERROR(CheckRawSize(d.data(), K, 2, field));
      const auto* p = reinterpret_cast<const uint8_t*>(d.data().data());
      for (size_t i = 0; i < n; ++i) {
        const uint16_t z = static_cast<uint16_t>(p[2 * i] | (p[2 * i + 1] << 8));
        out[i] = static_cast<float>(z * scale);
      }
      return depth;
    }
    case v1::DEPTH_RAW_F32: {
      NGF_RETURN_IF_ERROR(CheckRawSize(d.data(), K, 4, field));
      std::memcpy(out, d.data().data(), n * sizeof(float));
      for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(out[i]) || out[i] < 0) out[i] = 0;
      }
      return depth;
    }
    case v1::DEPTH_PNG16: {
      auto png = io::DecodeDepthPng(d.data(), std::string(field));
      if (!png.ok()) return Bad(field, png.status().message());
      if (png->width() != K.width || png->height() != K.height) {
        return Bad(field, "PNG is ", png->width(), "x", png->height(), ", the intrinsics say ",
                   K.width, "x", K.height);
      }
      // DecodeDepthPng reads millimetres.
      const float rescale = static_cast<float>(scale / 0.001);
      for (size_t i = 0; i < n; ++i) out[i] = png->data()[i] * rescale;
      return depth;
    }
    default:
      return Bad(field, "encoding ", static_cast<int>(d.encoding()),
                 " is not DEPTH_RAW_Z16, DEPTH_PNG16 or DEPTH_RAW_F32");
  }
}

absl::StatusOr<ColorImage> DecodeColor(const v1::ColorImage& c, const CameraIntrinsics& K,
                                       absl::string_view field) {
  if (c.encoding() == v1::COLOR_ENCODING_UNSPECIFIED && c.data().empty()) return ColorImage();
  NGF_RETURN_IF_ERROR(CheckSize(c.width(), c.height(), K, field));
  switch (c.encoding()) {
    case v1::COLOR_RAW_RGB8: {
      NGF_RETURN_IF_ERROR(CheckRawSize(c.data(), K, 3, field));
      ColorImage rgb(K.width, K.height, 3);
      std::memcpy(rgb.data(), c.data().data(), c.data().size());
      return rgb;
    }
    case v1::COLOR_PNG: {
      auto png = io::DecodeColorPng(c.data(), std::string(field));
      if (!png.ok()) return Bad(field, png.status().message());
      if (png->width() != K.width || png->height() != K.height) {
        return Bad(field, "PNG is ", png->width(), "x", png->height(), ", the intrinsics say ",
                   K.width, "x", K.height);
      }
      return *std::move(png);
    }
    case v1::COLOR_JPEG:
      return DecodeJpeg(c.data(), K, field);
    default:
      return Bad(field, "encoding ", static_cast<int>(c.encoding()),
                 " is not COLOR_RAW_RGB8, COLOR_PNG or COLOR_JPEG");
  }
}

absl::StatusOr<RgbdFrame> DecodeObserve(const v1::ObserveRequest& req, const FrameLimits& limits,
                                        absl::string_view field) {
  RgbdFrame f;
  if (!req.has_intrinsics()) return Bad(absl::StrCat(field, ".intrinsics"), "missing");
  NGF_ASSIGN_OR_RETURN(f.intrinsics,
                       FromProto(req.intrinsics(), absl::StrCat(field, ".intrinsics"), limits));
  if (!req.has_t_w_c()) return Bad(absl::StrCat(field, ".T_W_C"), "missing");
  NGF_ASSIGN_OR_RETURN(f.T_W_C, FromProto(req.t_w_c(), absl::StrCat(field, ".T_W_C")));
  NGF_ASSIGN_OR_RETURN(f.depth_m,
                       DecodeDepth(req.depth(), f.intrinsics, absl::StrCat(field, ".depth")));
  NGF_ASSIGN_OR_RETURN(f.rgb,
                       DecodeColor(req.color(), f.intrinsics, absl::StrCat(field, ".color")));
  if (auto s = f.Validate(); !s.ok()) return Bad(field, s.message());
  return f;
}

void ToProto(const DepthImage& depth_m, v1::DepthImage* out) {
  out->set_width(static_cast<uint32_t>(depth_m.width()));
  out->set_height(static_cast<uint32_t>(depth_m.height()));
  out->set_encoding(v1::DEPTH_RAW_F32);
  out->set_data(depth_m.data(), depth_m.num_pixels() * sizeof(float));
}

void ToProto(const ColorImage& rgb, v1::ColorImage* out) {
  out->set_width(static_cast<uint32_t>(rgb.width()));
  out->set_height(static_cast<uint32_t>(rgb.height()));
  out->set_encoding(v1::COLOR_RAW_RGB8);
  out->set_data(rgb.data(), rgb.vector().size());
}

void ToProto(const FloatImage& image, v1::FloatImage* out) {
  out->set_width(static_cast<uint32_t>(image.width()));
  out->set_height(static_cast<uint32_t>(image.height()));
  out->set_data(image.data(), image.vector().size() * sizeof(float));
}

void ToProto(const grasp::Grasp& g, v1::Grasp* out) {
  out->set_score(static_cast<float>(g.score));
  out->set_width(static_cast<float>(g.width));
  out->set_height(static_cast<float>(g.height));
  out->set_depth(static_cast<float>(g.depth));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out->add_rotation(static_cast<float>(g.R(r, c)));
  }
  for (int i = 0; i < 3; ++i) out->add_translation(static_cast<float>(g.t(i)));
  out->set_object_id(g.object_id);
}

absl::StatusOr<grasp::Grasp> FromProto(const v1::Grasp& g, absl::string_view field) {
  if (g.rotation_size() != 9 || g.translation_size() != 3) {
    return Bad(field, "needs 9 rotation and 3 translation values, got ", g.rotation_size(), " and ",
               g.translation_size());
  }
  grasp::Grasp out;
  for (int i = 0; i < 9; ++i) out.R(i / 3, i % 3) = g.rotation(i);
  for (int i = 0; i < 3; ++i) out.t(i) = g.translation(i);
  if (!out.R.allFinite() || !out.t.allFinite()) return Bad(field, "non-finite pose");
  Eigen::JacobiSVD<Mat3d> svd(out.R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  out.R = svd.matrixU() * svd.matrixV().transpose();
  if (out.R.determinant() < 0) return Bad(field, "reflected rotation");
  out.score = g.score();
  out.width = g.width();
  out.height = g.height();
  out.depth = g.depth();
  out.object_id = g.object_id();
  return out;
}

absl::Status ValidateSceneId(absl::string_view id, absl::string_view field) {
  if (id.empty() || id.size() > 64) {
    return Bad(field, "scene id must be 1-64 characters, got ", id.size());
  }
  if (id[0] == '.') return Bad(field, "scene id '", io::EscapeForMessage(id), "' starts with '.'");
  for (char ch : id) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '-' || ch == '.';
    if (!ok) {
      return Bad(field, "scene id '", io::EscapeForMessage(id),
                 "' may hold only letters, digits, '_', '-' and '.'");
    }
  }
  return absl::OkStatus();
}

}  // namespace ngf::api
