// An Intel RealSense (D400 series) RGB-D camera through librealsense2.
//
//   auto camera = RealSenseCamera::Open(config);  // pipeline started, warm-up frames dropped
//   auto captured = camera->Capture(T_W_C);        // one depth+colour frameset, aligned
//
// Open enables a Z16 depth stream (config.depth_width × depth_height, default the colour size)
// and an RGB8 colour stream (config.width × height), both at config.fps, starts an
// rs2::pipeline, reads the depth scale from the device's depth sensor
// (rs2::depth_sensor::get_depth_scale) and the intrinsics from the colour stream profile
// (rs2::video_stream_profile::get_intrinsics; distortion handled as realsense_frames.h says:
// non-zero Brown–Conrady coefficients are ignored with one warning at Open, fish-eye ones are an
// error), then drops config.warmup_frames framesets. Capture waits for the next frameset
// (config.timeout_ms), aligns depth to colour (rs2::align) and converts it
// (AssembleRealSenseFrame): depth in metres (0 = invalid), colour, the colour intrinsics; the
// pose passed in is copied to frame.T_W_C (has_pose = false), timestamp_s is the colour frame's
// device timestamp.
//
// Errors: librealsense2 exceptions become Unavailable (no device, disconnected, stream not
// supported: the message is the SDK's, with the failing call); a wait that times out is
// DeadlineExceeded naming the timeout; malformed frames are InvalidArgument.
//
// Availability: the product library has this class only when CMake found librealsense2
// (NGF_WITH_REALSENSE; NGF_HAVE_REALSENSE=1 is then defined for users of ngf_bridges). Tests
// build the same source against a stand-in of the SDK (tests/clients/bridges/rs2_standin), in
// the inline namespace `standin` (NGF_REALSENSE_STANDIN=1) so both can be linked together.
//
// Thread safety: one thread at a time (Camera). The destructor stops the pipeline.
#ifndef NGF_BRIDGES_REALSENSE_CAMERA_H_
#define NGF_BRIDGES_REALSENSE_CAMERA_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "ngf/bridges/camera.h"
#include "ngf/bridges/realsense_frames.h"

namespace ngf::bridges {
#if defined(NGF_REALSENSE_STANDIN) && NGF_REALSENSE_STANDIN
inline namespace standin {
#endif

class RealSenseCamera : public Camera {
 public:
  // Starts the camera; errors of config.Validate(), then as above.
  static absl::StatusOr<std::unique_ptr<RealSenseCamera>> Open(const RealSenseConfig& config);
  ~RealSenseCamera() override;
  RealSenseCamera(const RealSenseCamera&) = delete;
  RealSenseCamera& operator=(const RealSenseCamera&) = delete;

  std::string kind() const override { return "realsense"; }
  // `T_W_C` is not used by the device; it is copied into the frame.
  absl::StatusOr<CapturedFrame> Capture(const SE3& T_W_C) override;

  const RealSenseConfig& config() const;
  // Of the colour stream (depth is aligned to it).
  const CameraIntrinsics& intrinsics() const;
  // Metres per Z16 unit.
  double depth_scale() const;

 private:
  struct Impl;
  explicit RealSenseCamera(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

#if defined(NGF_REALSENSE_STANDIN) && NGF_REALSENSE_STANDIN
}  // namespace standin
#endif
}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_REALSENSE_CAMERA_H_
