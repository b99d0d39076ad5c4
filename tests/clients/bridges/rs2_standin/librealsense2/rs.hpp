// TEST-ONLY stand-in for librealsense2's C++ API (<librealsense2/rs.hpp>): exactly the subset
// the RealSense camera bridge (clients/cpp/bridges/src/realsense_camera.cc) uses, with the
// real names and signatures, over a fake device that makes its frames in memory. Never part of
// the product: only the test library ngf_realsense_standin_bridge puts this folder on its
// include path.
//
// Everything lives in namespace rs2_standin (aliased to rs2; the C-level types are brought into
// the global namespace), so a test binary may also link the real SDK without symbol clashes.
//
// The fake device is driven and observed through rs2_standin::fake::state() (one per process;
// call fake::Reset() at the start of each test):
//  - depth: Z16 values from depth_pattern(u, v, frame_number) (default DefaultDepth: 0 on
//    every fifth diagonal, else 400 + u + 2v + frame units), depth_scale (default 0.001);
//  - colour: RGB8 from color_pattern (default R = u, G = v, B = frame number, mod 256);
//  - rows are padded by row_padding_bytes (default 4) so strides differ from width × bpp;
//  - rs2::align to colour resamples by evaluating depth_pattern on the colour pixel grid,
//    aligned_width_delta / aligned_height_delta (default 0) inject a size mismatch;
//  - colour intrinsics: color_intrinsics, whose width/height 0 mean the requested size;
//  - failures: device_connected = false (start throws "No device connected"),
//    has_depth_sensor = false, framesets_before_stall ≥ 0 (afterwards every wait times out),
//    drop_color_frame.
// Thread safety: none (tests drive it from one thread).
#ifndef NGF_TESTS_RS2_STANDIN_LIBREALSENSE2_RS_HPP_
#define NGF_TESTS_RS2_STANDIN_LIBREALSENSE2_RS_HPP_

#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace rs2_standin {

// C-level types, with librealsense2's values.
typedef enum rs2_stream {
  RS2_STREAM_ANY = 0,
  RS2_STREAM_DEPTH = 1,
  RS2_STREAM_COLOR = 2
} rs2_stream;
typedef enum rs2_format {
  RS2_FORMAT_ANY = 0,
  RS2_FORMAT_Z16 = 1,
  RS2_FORMAT_RGB8 = 5,
  RS2_FORMAT_BGR8 = 6
} rs2_format;
typedef enum rs2_distortion {
  RS2_DISTORTION_NONE,
  RS2_DISTORTION_MODIFIED_BROWN_CONRADY,
  RS2_DISTORTION_INVERSE_BROWN_CONRADY,
  RS2_DISTORTION_FTHETA,
  RS2_DISTORTION_BROWN_CONRADY,
  RS2_DISTORTION_KANNALA_BRANDT4,
  RS2_DISTORTION_COUNT
} rs2_distortion;
typedef enum rs2_exception_type {
  RS2_EXCEPTION_TYPE_UNKNOWN,
  RS2_EXCEPTION_TYPE_CAMERA_DISCONNECTED,
  RS2_EXCEPTION_TYPE_BACKEND,
  RS2_EXCEPTION_TYPE_INVALID_VALUE,
  RS2_EXCEPTION_TYPE_WRONG_API_CALL_SEQUENCE,
  RS2_EXCEPTION_TYPE_NOT_IMPLEMENTED,
} rs2_exception_type;
typedef struct rs2_intrinsics {
  int width;
  int height;
  float ppx;
  float ppy;
  float fx;
  float fy;
  rs2_distortion model;
  float coeffs[5];
} rs2_intrinsics;

class error : public std::runtime_error {
 public:
  explicit error(const std::string& message, std::string function = "", std::string args = "",
                 rs2_exception_type type = RS2_EXCEPTION_TYPE_UNKNOWN)
      : std::runtime_error(message),
        function_(std::move(function)),
        args_(std::move(args)),
        type_(type) {}
  const std::string& get_failed_function() const { return function_; }
  const std::string& get_failed_args() const { return args_; }
  rs2_exception_type get_type() const { return type_; }

 private:
  std::string function_, args_;
  rs2_exception_type type_;
};

namespace fake {

struct StreamRequest {
  rs2_stream stream;
  int width, height;
  rs2_format format;
  int fps;
};

inline uint16_t DefaultDepth(int u, int v, int64_t frame) {
  if ((u + v) % 5 == 0) return 0;
  return static_cast<uint16_t>(400 + u + 2 * v + frame);
}

struct State {
  // Device model and failure injection.
  bool device_connected = true;
  bool has_depth_sensor = true;
  float depth_scale = 0.001f;
  rs2_intrinsics color_intrinsics{0,
                                  0,
                                  0.f,
                                  0.f,
                                  0.f,
                                  0.f,
                                  RS2_DISTORTION_INVERSE_BROWN_CONRADY,
                                  {0, 0, 0, 0, 0}};  // fx 0: fx = fy = width, centred
  std::function<uint16_t(int u, int v, int64_t frame)> depth_pattern = DefaultDepth;
  std::function<void(int u, int v, int64_t frame, uint8_t* rgb)> color_pattern =
      [](int u, int v, int64_t frame, uint8_t* rgb) {
        rgb[0] = static_cast<uint8_t>(u);
        rgb[1] = static_cast<uint8_t>(v);
        rgb[2] = static_cast<uint8_t>(frame);
      };
  int row_padding_bytes = 4;
  int aligned_width_delta = 0, aligned_height_delta = 0;
  int64_t framesets_before_stall = -1;  // -1: never stalls
  bool drop_color_frame = false;
  double first_timestamp_ms = 1000.0, frame_period_ms = 1000.0 / 30;
  // Observations.
  std::vector<StreamRequest> requests;  // of the last start
  int starts = 0, stops = 0;
  bool streaming = false;
  int64_t framesets_delivered = 0;
  unsigned int last_timeout_ms = 0;
};

inline State& state() {
  static State s;
  return s;
}
inline void Reset() { state() = State(); }

}  // namespace fake

namespace detail {

struct FrameData {
  rs2_stream stream = RS2_STREAM_ANY;
  rs2_format format = RS2_FORMAT_ANY;
  int width = 0, height = 0, bpp = 0, stride = 0;
  int64_t number = 0;
  double timestamp_ms = 0;
  std::vector<uint8_t> bytes;
};

inline std::shared_ptr<FrameData> NewFrame(rs2_stream s, rs2_format f, int w, int h, int bpp,
                                           int64_t number) {
  auto d = std::make_shared<FrameData>();
  d->stream = s;
  d->format = f;
  d->width = w;
  d->height = h;
  d->bpp = bpp;
  d->stride = w * bpp + fake::state().row_padding_bytes;
  d->number = number;
  d->timestamp_ms = fake::state().first_timestamp_ms + number * fake::state().frame_period_ms;
  d->bytes.assign(static_cast<size_t>(d->stride) * h, 0xAB);  // padding is garbage
  return d;
}

inline std::shared_ptr<FrameData> DepthFrame(int w, int h, int64_t number) {
  auto d = NewFrame(RS2_STREAM_DEPTH, RS2_FORMAT_Z16, w, h, 2, number);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const uint16_t z = fake::state().depth_pattern(u, v, number);
      std::memcpy(d->bytes.data() + static_cast<size_t>(v) * d->stride + 2 * u, &z, 2);
    }
  }
  return d;
}

inline std::shared_ptr<FrameData> ColorFrame(int w, int h, int64_t number) {
  auto d = NewFrame(RS2_STREAM_COLOR, RS2_FORMAT_RGB8, w, h, 3, number);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      fake::state().color_pattern(u, v, number,
                                  d->bytes.data() + static_cast<size_t>(v) * d->stride + 3 * u);
    }
  }
  return d;
}

}  // namespace detail

class frame {
 public:
  frame() = default;
  explicit frame(std::shared_ptr<const detail::FrameData> d) : data_(std::move(d)) {}
  operator bool() const { return data_ != nullptr; }
  const void* get_data() const { return data_ ? data_->bytes.data() : nullptr; }
  double get_timestamp() const { return data_ ? data_->timestamp_ms : 0; }
  template <class T>
  T as() const {
    return T(*this);
  }
  const detail::FrameData* fake_data() const { return data_.get(); }  // stand-in only

 protected:
  std::shared_ptr<const detail::FrameData> data_;
};

class video_frame : public frame {
 public:
  video_frame(const frame& f) : frame(f) {  // NOLINT: implicit, as in librealsense2
    if (data_ && data_->width <= 0) data_.reset();
  }
  int get_width() const { return data_ ? data_->width : 0; }
  int get_height() const { return data_ ? data_->height : 0; }
  int get_stride_in_bytes() const { return data_ ? data_->stride : 0; }
  int get_bytes_per_pixel() const { return data_ ? data_->bpp : 0; }
};

class depth_frame : public video_frame {
 public:
  depth_frame(const frame& f) : video_frame(f) {  // NOLINT: implicit, as in librealsense2
    if (data_ && data_->format != RS2_FORMAT_Z16) data_.reset();
  }
};

class frameset {
 public:
  frameset() = default;
  explicit frameset(std::vector<frame> frames) : frames_(std::move(frames)) {}
  size_t size() const { return frames_.size(); }
  depth_frame get_depth_frame() const { return First(RS2_STREAM_DEPTH); }
  video_frame get_color_frame() const { return First(RS2_STREAM_COLOR); }

 private:
  frame First(rs2_stream s) const {
    for (const frame& f : frames_) {
      if (f.fake_data()->stream == s) return f;
    }
    return frame();
  }
  std::vector<frame> frames_;
};

class stream_profile {
 public:
  stream_profile() = default;
  stream_profile(rs2_stream s, rs2_format f, int fps, rs2_intrinsics intrinsics)
      : stream_(s), format_(f), fps_(fps), intrinsics_(intrinsics), valid_(true) {}
  rs2_stream stream_type() const { return stream_; }
  rs2_format format() const { return format_; }
  int fps() const { return fps_; }
  operator bool() const { return valid_; }
  template <class T>
  T as() const {
    return T(*this);
  }

 protected:
  rs2_stream stream_ = RS2_STREAM_ANY;
  rs2_format format_ = RS2_FORMAT_ANY;
  int fps_ = 0;
  rs2_intrinsics intrinsics_{};
  bool valid_ = false;
};

class video_stream_profile : public stream_profile {
 public:
  video_stream_profile() = default;
  explicit video_stream_profile(const stream_profile& sp) : stream_profile(sp) {}
  int width() const { return intrinsics_.width; }
  int height() const { return intrinsics_.height; }
  rs2_intrinsics get_intrinsics() const {
    if (!valid_) throw error("null pointer passed for argument \"from\"", "rs2_get_intrinsics");
    return intrinsics_;
  }
};

class sensor {
 public:
  sensor() = default;
  explicit sensor(bool is_depth) : valid_(true), is_depth_(is_depth) {}
  operator bool() const { return valid_; }
  template <class T>
  T as() const {
    return T(*this);
  }

 protected:
  bool valid_ = false;
  bool is_depth_ = false;
};

class depth_sensor : public sensor {
 public:
  depth_sensor(sensor s) : sensor(s) {  // NOLINT: implicit, as in librealsense2
    if (!is_depth_) valid_ = false;
  }
  float get_depth_scale() const {
    if (!valid_) throw error("null pointer passed for argument \"sensor\"", "rs2_get_depth_scale");
    return fake::state().depth_scale;
  }
};

class device {
 public:
  std::vector<sensor> query_sensors() const {
    std::vector<sensor> sensors{sensor(false)};  // the RGB camera
    if (fake::state().has_depth_sensor) sensors.push_back(sensor(true));
    return sensors;
  }
  template <class T>
  T first() const {
    for (auto&& s : query_sensors()) {
      if (auto t = s.as<T>()) return t;
    }
    throw error("Could not find requested sensor type!");
  }
};

class config {
 public:
  void enable_stream(rs2_stream stream_type, int width, int height,
                     rs2_format format = RS2_FORMAT_ANY, int framerate = 0) {
    requests_.push_back(fake::StreamRequest{stream_type, width, height, format, framerate});
  }
  const std::vector<fake::StreamRequest>& fake_requests() const { return requests_; }

 private:
  std::vector<fake::StreamRequest> requests_;
};

class pipeline_profile {
 public:
  pipeline_profile() = default;
  explicit pipeline_profile(std::vector<stream_profile> streams) : streams_(std::move(streams)) {}
  device get_device() const { return device(); }
  stream_profile get_stream(rs2_stream stream_type, int stream_index = -1) const {
    (void)stream_index;
    for (const stream_profile& s : streams_) {
      if (s.stream_type() == stream_type) return s;
    }
    throw std::runtime_error("Profile does not contain the requested stream");
  }

 private:
  std::vector<stream_profile> streams_;
};

class pipeline {
 public:
  pipeline_profile start(const config& config) {
    fake::State& st = fake::state();
    if (!st.device_connected) {
      throw error("No device connected", "rs2_pipeline_start_with_config", "pipe:0x1, config:0x2");
    }
    if (st.streaming) {
      throw error("start() cannot be called before stop()", "rs2_pipeline_start_with_config", "",
                  RS2_EXCEPTION_TYPE_WRONG_API_CALL_SEQUENCE);
    }
    st.requests = config.fake_requests();
    std::vector<stream_profile> profiles;
    for (const fake::StreamRequest& r : st.requests) profiles.push_back(Resolve(r));
    ++st.starts;
    st.streaming = true;
    return pipeline_profile(profiles);
  }

  void stop() {
    fake::State& st = fake::state();
    if (!st.streaming) {
      throw error("stop() cannot be called before start()", "rs2_pipeline_stop", "",
                  RS2_EXCEPTION_TYPE_WRONG_API_CALL_SEQUENCE);
    }
    st.streaming = false;
    ++st.stops;
  }

  bool try_wait_for_frames(frameset* f, unsigned int timeout_ms = 15000) const {
    fake::State& st = fake::state();
    if (!st.streaming) {
      throw error("try_wait_for_frames cannot be called before start()",
                  "rs2_pipeline_try_wait_for_frames", "",
                  RS2_EXCEPTION_TYPE_WRONG_API_CALL_SEQUENCE);
    }
    st.last_timeout_ms = timeout_ms;
    if (st.framesets_before_stall >= 0 && st.framesets_delivered >= st.framesets_before_stall) {
      return false;
    }
    const int64_t n = st.framesets_delivered++;
    std::vector<frame> frames;
    for (const fake::StreamRequest& r : st.requests) {
      if (r.stream == RS2_STREAM_DEPTH) {
        frames.emplace_back(detail::DepthFrame(r.width, r.height, n));
      } else if (!st.drop_color_frame) {
        frames.emplace_back(detail::ColorFrame(r.width, r.height, n));
      }
    }
    *f = frameset(std::move(frames));
    return true;
  }

 private:
  static stream_profile Resolve(const fake::StreamRequest& r) {
    const bool depth_ok = r.stream == RS2_STREAM_DEPTH && r.format == RS2_FORMAT_Z16;
    const bool color_ok = r.stream == RS2_STREAM_COLOR &&
                          (r.format == RS2_FORMAT_RGB8 || r.format == RS2_FORMAT_BGR8);
    if ((!depth_ok && !color_ok) || r.width <= 0 || r.height <= 0) {
      throw error("Couldn't resolve requests", "rs2_pipeline_start_with_config");
    }
    rs2_intrinsics in = fake::state().color_intrinsics;
    if (r.stream == RS2_STREAM_DEPTH || in.width == 0) {
      in.width = r.width;
      in.height = r.height;
    }
    if (in.fx == 0) {
      in.fx = in.fy = static_cast<float>(r.width);
      in.ppx = 0.5f * (r.width - 1);
      in.ppy = 0.5f * (r.height - 1);
    }
    return stream_profile(r.stream, r.format, r.fps, in);
  }
};

// Depth aligned to colour: the depth pattern evaluated on the colour grid.
class align {
 public:
  align(rs2_stream align_to) : align_to_(align_to) {}  // NOLINT: as in librealsense2
  frameset process(frameset frames) {
    if (align_to_ != RS2_STREAM_COLOR) throw error("stand-in aligns to colour only");
    const video_frame color = frames.get_color_frame();
    const depth_frame depth = frames.get_depth_frame();
    if (!color || !depth) return frames;  // as the SDK: nothing to align
    const fake::State& st = fake::state();
    const int64_t n = depth.fake_data()->number;
    std::vector<frame> out;
    out.emplace_back(detail::DepthFrame(color.get_width() + st.aligned_width_delta,
                                        color.get_height() + st.aligned_height_delta, n));
    out.push_back(color);
    return frameset(std::move(out));
  }

 private:
  rs2_stream align_to_;
};

}  // namespace rs2_standin

namespace rs2 = rs2_standin;
using rs2_standin::rs2_distortion;
using rs2_standin::RS2_DISTORTION_BROWN_CONRADY;
using rs2_standin::RS2_DISTORTION_FTHETA;
using rs2_standin::RS2_DISTORTION_INVERSE_BROWN_CONRADY;
using rs2_standin::RS2_DISTORTION_KANNALA_BRANDT4;
using rs2_standin::RS2_DISTORTION_MODIFIED_BROWN_CONRADY;
using rs2_standin::RS2_DISTORTION_NONE;
using rs2_standin::rs2_format;
using rs2_standin::RS2_FORMAT_ANY;
using rs2_standin::RS2_FORMAT_BGR8;
using rs2_standin::RS2_FORMAT_RGB8;
using rs2_standin::RS2_FORMAT_Z16;
using rs2_standin::rs2_intrinsics;
using rs2_standin::rs2_stream;
using rs2_standin::RS2_STREAM_ANY;
using rs2_standin::RS2_STREAM_COLOR;
using rs2_standin::RS2_STREAM_DEPTH;

#endif  // NGF_TESTS_RS2_STANDIN_LIBREALSENSE2_RS_HPP_
