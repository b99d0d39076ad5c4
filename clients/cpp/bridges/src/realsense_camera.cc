// Built only against librealsense2 (NGF_HAVE_REALSENSE) or its test stand-in
// (NGF_REALSENSE_STANDIN); see clients/cpp/bridges/CMakeLists.txt.
#include "ngf/bridges/realsense_camera.h"

#include <exception>
#include <librealsense2/rs.hpp>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/core/warning.h"

namespace ngf::bridges {
#if defined(NGF_REALSENSE_STANDIN) && NGF_REALSENSE_STANDIN
inline namespace standin {
#endif
namespace {

// " (in rs2_pipeline_start(...))" when the SDK names the failing call, "" otherwise.
std::string FailedCall(const rs2::error& e) {
  if (e.get_failed_function().empty()) return "";
  return absl::StrCat(" (in ", e.get_failed_function(), "(", e.get_failed_args(), "))");
}

// Runs `body` (returning absl::Status or StatusOr), turning SDK exceptions into Unavailable.
template <typename Fn>
auto Guarded(const char* what, Fn&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const rs2::error& e) {
    return absl::UnavailableError(absl::StrCat("RealSense ", what, ": ", e.what(), FailedCall(e)));
  } catch (const std::exception& e) {
    return absl::UnavailableError(absl::StrCat("RealSense ", what, ": ", e.what()));
  }
}

RealSenseStreamIntrinsics FromRs2(const rs2_intrinsics& in) {
  RealSenseStreamIntrinsics out;
  out.width = in.width;
  out.height = in.height;
  out.fx = in.fx;
  out.fy = in.fy;
  out.ppx = in.ppx;
  out.ppy = in.ppy;
  out.model = RealSenseDistortionFromInt(static_cast<int>(in.model));
  for (int i = 0; i < 5; ++i) out.coeffs[i] = in.coeffs[i];
  return out;
}

RealSenseImageView ViewOf(const rs2::video_frame& f) {
  return RealSenseImageView{f.get_data(), f.get_width(), f.get_height(), f.get_stride_in_bytes(),
                            f.get_bytes_per_pixel()};
}

rs2::config StreamConfig(const RealSenseConfig& c) {
  rs2::config cfg;
  const int dw = c.depth_width > 0 ? c.depth_width : c.width;
  const int dh = c.depth_height > 0 ? c.depth_height : c.height;
  cfg.enable_stream(RS2_STREAM_DEPTH, dw, dh, RS2_FORMAT_Z16, c.fps);
  cfg.enable_stream(RS2_STREAM_COLOR, c.width, c.height, RS2_FORMAT_RGB8, c.fps);
  return cfg;
}

}  // namespace

struct RealSenseCamera::Impl {
  RealSenseConfig config;
  rs2::pipeline pipeline;
  rs2::align align{RS2_STREAM_COLOR};
  bool started = false;
  CameraIntrinsics intrinsics;
  double depth_scale = 0;

  absl::Status Start();
  absl::Status Warmup();
  // The next frameset, or DeadlineExceeded after config.timeout_ms; `what` names the step.
  absl::StatusOr<rs2::frameset> Next(const std::string& what);
  absl::StatusOr<CapturedFrame> Convert(const rs2::frameset& frames, const SE3& T_W_C);
};

absl::Status RealSenseCamera::Impl::Start() {
  rs2::pipeline_profile profile = pipeline.start(StreamConfig(config));
  started = true;
  depth_scale = profile.get_device().first<rs2::depth_sensor>().get_depth_scale();
  const rs2_intrinsics color =
      profile.get_stream(RS2_STREAM_COLOR).as<rs2::video_stream_profile>().get_intrinsics();
  std::string warning;
  NGF_ASSIGN_OR_RETURN(intrinsics, IntrinsicsFromRealSense(FromRs2(color), &warning));
  if (!warning.empty()) Warn(warning);
  return absl::OkStatus();
}

absl::Status RealSenseCamera::Impl::Warmup() {
  for (int i = 0; i < config.warmup_frames; ++i) {
    NGF_RETURN_IF_ERROR(
        Next(absl::StrCat("warm-up frameset ", i + 1, " of ", config.warmup_frames)).status());
  }
  return absl::OkStatus();
}

absl::StatusOr<rs2::frameset> RealSenseCamera::Impl::Next(const std::string& what) {
  rs2::frameset frames;
  if (!pipeline.try_wait_for_frames(&frames, static_cast<unsigned int>(config.timeout_ms))) {
    return absl::DeadlineExceededError(absl::StrCat("RealSense ", what, ": no frameset within ",
                                                    config.timeout_ms, " ms (wait_for_frames)"));
  }
  return frames;
}

absl::StatusOr<CapturedFrame> RealSenseCamera::Impl::Convert(const rs2::frameset& frames,
                                                             const SE3& T_W_C) {
  rs2::frameset aligned = align.process(frames);
  rs2::depth_frame depth = aligned.get_depth_frame();
  rs2::video_frame color = aligned.get_color_frame();
  if (!depth || !color) {
    return absl::UnavailableError(
        absl::StrCat("RealSense frameset lacks its ", depth ? "colour" : "depth", " frame"));
  }
  return AssembleRealSenseFrame(ViewOf(depth), ViewOf(color), depth_scale, intrinsics,
                                color.get_timestamp(), T_W_C);
}

RealSenseCamera::RealSenseCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

RealSenseCamera::~RealSenseCamera() {
  if (!impl_ || !impl_->started) return;
  try {
    impl_->pipeline.stop();
  } catch (const std::exception& e) {
    Warn(absl::StrCat("RealSense: stopping the pipeline failed: ", e.what()));
  }
}

absl::StatusOr<std::unique_ptr<RealSenseCamera>> RealSenseCamera::Open(
    const RealSenseConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  return Guarded("open", [&]() -> absl::StatusOr<std::unique_ptr<RealSenseCamera>> {
    // The camera owns the pipeline first, so a failed start or warm-up stops it (destructor).
    std::unique_ptr<RealSenseCamera> camera(new RealSenseCamera(std::make_unique<Impl>()));
    camera->impl_->config = config;
    NGF_RETURN_IF_ERROR(camera->impl_->Start());
    NGF_RETURN_IF_ERROR(camera->impl_->Warmup());
    return camera;
  });
}

absl::StatusOr<CapturedFrame> RealSenseCamera::Capture(const SE3& T_W_C) {
  return Guarded("capture", [&]() -> absl::StatusOr<CapturedFrame> {
    NGF_ASSIGN_OR_RETURN(rs2::frameset frames, impl_->Next("capture"));
    return impl_->Convert(frames, T_W_C);
  });
}

const RealSenseConfig& RealSenseCamera::config() const { return impl_->config; }
const CameraIntrinsics& RealSenseCamera::intrinsics() const { return impl_->intrinsics; }
double RealSenseCamera::depth_scale() const { return impl_->depth_scale; }

#if defined(NGF_REALSENSE_STANDIN) && NGF_REALSENSE_STANDIN
}  // namespace standin
#endif
}  // namespace ngf::bridges
