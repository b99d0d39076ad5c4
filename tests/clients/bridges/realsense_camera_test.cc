// The RealSense bridge: its conversions directly, and the whole camera against the test-only
// librealsense2 stand-in (rs2_standin/librealsense2/rs.hpp), whose fake device makes the
// frames and injects failures.
#include "ngf/bridges/realsense_camera.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <librealsense2/rs.hpp>
#include <string>
#include <vector>

#include "ngf/bridges/realsense_frames.h"
#include "ngf/core/warning.h"

namespace ngf::bridges {
namespace {

using ::testing::HasSubstr;
namespace fake = ::rs2_standin::fake;

// ---------------------------------------------------------------------------------------------
// Conversions (realsense_frames.h).

struct Z16Buffer {
  int width, height, stride;
  std::vector<uint8_t> bytes;
  Z16Buffer(int w, int h, int padding) : width(w), height(h), stride(2 * w + padding) {
    bytes.assign(static_cast<size_t>(stride) * h, 0xFF);  // padding must not be read
  }
  void Set(int u, int v, uint16_t z) { std::memcpy(&bytes[v * stride + 2 * u], &z, 2); }
  RealSenseImageView View() const { return {bytes.data(), width, height, stride, 2}; }
};

TEST(RealSenseFramesTest, Z16TimesDepthScaleIsMetresAndZeroStaysInvalid) {
  Z16Buffer z(5, 3, 6);
  for (int v = 0; v < 3; ++v) {
    for (int u = 0; u < 5; ++u) z.Set(u, v, static_cast<uint16_t>(u == v ? 0 : 1000 * u + v));
  }
  z.Set(4, 2, 65535);
  for (double scale : {0.001, 0.000125}) {
    auto depth = DepthFromZ16(z.View(), scale);
    ASSERT_TRUE(depth.ok()) << depth.status();
    ASSERT_EQ(depth->width(), 5);
    ASSERT_EQ(depth->height(), 3);
    for (int v = 0; v < 3; ++v) {
      for (int u = 0; u < 5; ++u) {
        const double raw = u == v ? 0 : (u == 4 && v == 2 ? 65535 : 1000 * u + v);
        EXPECT_FLOAT_EQ(depth->at(u, v), static_cast<float>(raw * scale)) << u << "," << v;
      }
    }
    EXPECT_EQ(depth->at(1, 1), 0.0f);
  }
}

TEST(RealSenseFramesTest, MalformedFramesAndScalesAreRejected) {
  Z16Buffer z(4, 2, 0);
  RealSenseImageView view = z.View();
  EXPECT_THAT(DepthFromZ16(view, 0.0).status().message(), HasSubstr("depth scale"));
  EXPECT_FALSE(DepthFromZ16(view, -0.001).ok());
  EXPECT_FALSE(DepthFromZ16(view, std::nan("")).ok());
  view.stride_bytes = 7;
  EXPECT_THAT(DepthFromZ16(view, 0.001).status().message(), HasSubstr("stride 7"));
  view = z.View();
  view.bytes_per_pixel = 3;
  EXPECT_THAT(DepthFromZ16(view, 0.001).status().message(), HasSubstr("3 bytes per pixel"));
  view = z.View();
  view.data = nullptr;
  EXPECT_THAT(DepthFromZ16(view, 0.001).status().message(), HasSubstr("no data"));
  EXPECT_FALSE(ColorFromRgb8(z.View()).ok()) << "2 bytes per pixel is not RGB8";
}

TEST(RealSenseFramesTest, Rgb8HonoursTheStride) {
  const int w = 3, h = 2, stride = 3 * w + 5;
  std::vector<uint8_t> bytes(stride * h, 0xEE);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      for (int c = 0; c < 3; ++c)
        bytes[v * stride + 3 * u + c] = static_cast<uint8_t>(u + 10 * v + 100 * c);
    }
  }
  auto color = ColorFromRgb8({bytes.data(), w, h, stride, 3});
  ASSERT_TRUE(color.ok()) << color.status();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(color->at(u, v, c), u + 10 * v + 100 * c);
    }
  }
}

TEST(RealSenseFramesTest, AlignedSizesMustMatchTheColourStream) {
  Z16Buffer depth(6, 4, 0);
  std::vector<uint8_t> rgb(6 * 4 * 3);
  const CameraIntrinsics K{6, 4, 5, 5, 2.5, 1.5};
  const RealSenseImageView color{rgb.data(), 6, 4, 18, 3};
  EXPECT_TRUE(CheckAlignedSizes(depth.View(), color, K).ok());
  Z16Buffer unaligned(8, 4, 0);
  const absl::Status s = CheckAlignedSizes(unaligned.View(), color, K);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("8x4"));
  EXPECT_THAT(s.message(), HasSubstr("6x4"));
  const CameraIntrinsics other{7, 4, 5, 5, 2.5, 1.5};
  EXPECT_THAT(CheckAlignedSizes(depth.View(), color, other).message(), HasSubstr("7x4"));
  auto assembled = AssembleRealSenseFrame(unaligned.View(), color, 0.001, K, 5.0, SE3());
  EXPECT_EQ(assembled.status().code(), absl::StatusCode::kInvalidArgument);
}

RealSenseStreamIntrinsics D435Colour() {
  RealSenseStreamIntrinsics in;
  in.width = 1280;
  in.height = 720;
  in.fx = 909.5;
  in.fy = 908.25;
  in.ppx = 641.5;
  in.ppy = 359.75;
  in.model = RealSenseDistortion::kInverseBrownConrady;
  return in;
}

TEST(RealSenseFramesTest, IntrinsicsAreThePinholeOfTheStream) {
  std::string warning = "stale";
  auto K = IntrinsicsFromRealSense(D435Colour(), &warning);
  ASSERT_TRUE(K.ok()) << K.status();
  EXPECT_EQ(*K, (CameraIntrinsics{1280, 720, 909.5, 908.25, 641.5, 359.75}));
  EXPECT_EQ(warning, "") << "zero coefficients are exact, nothing to warn about";
  RealSenseStreamIntrinsics bad = D435Colour();
  bad.fx = 0;
  EXPECT_THAT(IntrinsicsFromRealSense(bad, nullptr).status().message(), HasSubstr("fx"));
}

TEST(RealSenseFramesTest, BrownConradyCoefficientsAreIgnoredWithAWarning) {
  for (RealSenseDistortion model :
       {RealSenseDistortion::kBrownConrady, RealSenseDistortion::kModifiedBrownConrady,
        RealSenseDistortion::kInverseBrownConrady}) {
    RealSenseStreamIntrinsics in = D435Colour();
    in.model = model;
    in.coeffs = {0.12, -0.25, 0.001, 0, 0.05};
    std::string warning;
    auto K = IntrinsicsFromRealSense(in, &warning);
    ASSERT_TRUE(K.ok()) << K.status();
    EXPECT_EQ(K->fx, 909.5);
    EXPECT_THAT(warning, HasSubstr(RealSenseDistortionName(model)));
    EXPECT_THAT(warning, HasSubstr("0.12"));
    EXPECT_THAT(warning, HasSubstr("ignored"));
  }
}

TEST(RealSenseFramesTest, FisheyeCoefficientsAreRefused) {
  for (RealSenseDistortion model :
       {RealSenseDistortion::kFTheta, RealSenseDistortion::kKannalaBrandt4,
        RealSenseDistortion::kUnknown}) {
    RealSenseStreamIntrinsics in = D435Colour();
    in.model = model;
    in.coeffs = {0.3, 0, 0, 0, 0};
    auto K = IntrinsicsFromRealSense(in, nullptr);
    EXPECT_EQ(K.status().code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_THAT(K.status().message(), HasSubstr("pinhole"));
    in.coeffs = {0, 0, 0, 0, 0};
    EXPECT_TRUE(IntrinsicsFromRealSense(in, nullptr).ok()) << "zero coefficients are a pinhole";
  }
  EXPECT_EQ(RealSenseDistortionFromInt(3), RealSenseDistortion::kFTheta);
  EXPECT_EQ(RealSenseDistortionFromInt(42), RealSenseDistortion::kUnknown);
}

TEST(RealSenseFramesTest, ConfigValidationNamesTheField) {
  EXPECT_TRUE(RealSenseConfig().Validate().ok());
  RealSenseConfig c;
  c.fps = 0;
  EXPECT_THAT(c.Validate().message(), HasSubstr("fps"));
  c = RealSenseConfig();
  c.timeout_ms = 0;
  EXPECT_THAT(c.Validate().message(), HasSubstr("timeout_ms"));
  c = RealSenseConfig();
  c.depth_width = 848;
  EXPECT_THAT(c.Validate().message(), HasSubstr("depth_height"));
  c.depth_height = 480;
  EXPECT_TRUE(c.Validate().ok());
  c.warmup_frames = -1;
  EXPECT_THAT(c.Validate().message(), HasSubstr("warmup_frames"));
}

// ---------------------------------------------------------------------------------------------
// The camera against the stand-in SDK.

class RealSenseCameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fake::Reset();
    config_.width = 64;
    config_.height = 48;
    config_.fps = 15;
    config_.warmup_frames = 3;
    config_.timeout_ms = 250;
    previous_ = SetWarningHandler([this](const std::string& w) { warnings_.push_back(w); });
  }
  void TearDown() override {
    SetWarningHandler(previous_);
    fake::Reset();
  }

  RealSenseConfig config_;
  std::vector<std::string> warnings_;
  WarningHandler previous_;
};

TEST_F(RealSenseCameraTest, OpensZ16AndRgb8StreamsAndDropsTheWarmupFrames) {
  config_.depth_width = 48;
  config_.depth_height = 36;
  auto camera = RealSenseCamera::Open(config_);
  ASSERT_TRUE(camera.ok()) << camera.status();
  EXPECT_EQ((*camera)->kind(), "realsense");
  const fake::State& st = fake::state();
  ASSERT_EQ(st.requests.size(), 2u);
  EXPECT_EQ(st.requests[0].stream, RS2_STREAM_DEPTH);
  EXPECT_EQ(st.requests[0].format, RS2_FORMAT_Z16);
  EXPECT_EQ(st.requests[0].width, 48);
  EXPECT_EQ(st.requests[0].height, 36);
  EXPECT_EQ(st.requests[1].stream, RS2_STREAM_COLOR);
  EXPECT_EQ(st.requests[1].format, RS2_FORMAT_RGB8);
  EXPECT_EQ(st.requests[1].width, 64);
  EXPECT_EQ(st.requests[1].height, 48);
  for (const fake::StreamRequest& r : st.requests) EXPECT_EQ(r.fps, 15);
  EXPECT_EQ(st.starts, 1);
  EXPECT_EQ(st.framesets_delivered, 3);
  EXPECT_EQ(st.last_timeout_ms, 250u);
  EXPECT_TRUE(warnings_.empty());
}

TEST_F(RealSenseCameraTest, CaptureAppliesTheSensorsDepthScale) {
  fake::state().depth_scale = 0.000125f;  // not the usual 0.001: must come from the sensor
  auto camera = RealSenseCamera::Open(config_);
  ASSERT_TRUE(camera.ok()) << camera.status();
  EXPECT_DOUBLE_EQ((*camera)->depth_scale(), 0.000125f);
  const SE3 pose = SE3::Translation(Vec3d(0.1, 0.2, 0.3));
  for (int64_t n = 3; n < 5; ++n) {  // framesets 0–2 were the warm-up
    auto c = (*camera)->Capture(pose);
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_FALSE(c->has_pose);
    EXPECT_EQ(c->frame.T_W_C.MaxAbsDiff(pose), 0.0);
    EXPECT_TRUE(c->frame.Validate().ok()) << c->frame.Validate();
    EXPECT_DOUBLE_EQ(c->timestamp_s, (1000.0 + n * 1000.0 / 30) / 1000.0);
    int invalid = 0;
    for (int v = 0; v < 48; ++v) {
      for (int u = 0; u < 64; ++u) {
        const uint16_t raw = fake::DefaultDepth(u, v, n);
        ASSERT_FLOAT_EQ(c->frame.depth_m.at(u, v), static_cast<float>(raw * double{0.000125f}))
            << u << "," << v << " frame " << n;
        invalid += raw == 0;
        ASSERT_EQ(c->frame.rgb.at(u, v, 0), u);
        ASSERT_EQ(c->frame.rgb.at(u, v, 1), v);
        ASSERT_EQ(c->frame.rgb.at(u, v, 2), n);
      }
    }
    EXPECT_GT(invalid, 0);
  }
}

TEST_F(RealSenseCameraTest, IntrinsicsComeFromTheColourProfile) {
  fake::state().color_intrinsics = rs2_intrinsics{
      64, 48, 31.25f, 24.5f, 52.75f, 53.5f, RS2_DISTORTION_INVERSE_BROWN_CONRADY, {0, 0, 0, 0, 0}};
  auto camera = RealSenseCamera::Open(config_);
  ASSERT_TRUE(camera.ok()) << camera.status();
  const CameraIntrinsics expected{64, 48, 52.75, 53.5, 31.25, 24.5};
  EXPECT_EQ((*camera)->intrinsics(), expected);
  auto c = (*camera)->Capture(SE3());
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->frame.intrinsics, expected);
  EXPECT_TRUE(warnings_.empty());
}

TEST_F(RealSenseCameraTest, NonZeroBrownConradyIsWarnedOnceAndIgnored) {
  fake::state().color_intrinsics = rs2_intrinsics{
      64, 48, 31.5f, 23.5f, 50.0f, 50.0f, RS2_DISTORTION_BROWN_CONRADY, {0.1f, -0.2f, 0, 0, 0}};
  auto camera = RealSenseCamera::Open(config_);
  ASSERT_TRUE(camera.ok()) << camera.status();
  ASSERT_TRUE((*camera)->Capture(SE3()).ok());
  ASSERT_TRUE((*camera)->Capture(SE3()).ok());
  ASSERT_EQ(warnings_.size(), 1u);
  EXPECT_THAT(warnings_[0], HasSubstr("Brown-Conrady"));
  EXPECT_EQ((*camera)->intrinsics(), (CameraIntrinsics{64, 48, 50, 50, 31.5, 23.5}));
}

TEST_F(RealSenseCameraTest, FisheyeDistortionIsRefusedAndThePipelineStopped) {
  fake::state().color_intrinsics =
      rs2_intrinsics{64, 48, 31.5f, 23.5f, 50.0f, 50.0f, RS2_DISTORTION_FTHETA, {0.3f, 0, 0, 0, 0}};
  auto camera = RealSenseCamera::Open(config_);
  EXPECT_EQ(camera.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(camera.status().message(), HasSubstr("F-Theta"));
  EXPECT_EQ(fake::state().starts, 1);
  EXPECT_EQ(fake::state().stops, 1);
}

TEST_F(RealSenseCameraTest, AMisalignedDepthFrameIsAClearError) {
  fake::state().aligned_width_delta = 1;
  auto camera = RealSenseCamera::Open(config_);
  ASSERT_TRUE(camera.ok()) << camera.status();
  auto c = (*camera)->Capture(SE3());
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(c.status().message(), HasSubstr("aligned to colour is 65x48"));
  EXPECT_THAT(c.status().message(), HasSubstr("colour frame is 64x48"));
}

TEST_F(RealSenseCameraTest, ATimeoutIsDeadlineExceededNamingTheWait) {
  fake::state().framesets_before_stall = 4;  // warm-up (3) and one capture
  auto camera = RealSenseCamera::Open(config_);
  ASSERT_TRUE(camera.ok()) << camera.status();
  ASSERT_TRUE((*camera)->Capture(SE3()).ok());
  auto c = (*camera)->Capture(SE3());
  EXPECT_EQ(c.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_THAT(c.status().message(), HasSubstr("no frameset within 250 ms"));
}

TEST_F(RealSenseCameraTest, ATimeoutDuringWarmupFailsOpen) {
  fake::state().framesets_before_stall = 1;
  auto camera = RealSenseCamera::Open(config_);
  EXPECT_EQ(camera.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_THAT(camera.status().message(), HasSubstr("warm-up frameset 2 of 3"));
  EXPECT_EQ(fake::state().stops, 1) << "a failed open stops the pipeline";
}

TEST_F(RealSenseCameraTest, AMissingDeviceIsUnavailable) {
  fake::state().device_connected = false;
  auto camera = RealSenseCamera::Open(config_);
  EXPECT_EQ(camera.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(camera.status().message(), HasSubstr("No device connected"));
  EXPECT_THAT(camera.status().message(), HasSubstr("rs2_pipeline_start_with_config"));
  EXPECT_EQ(fake::state().stops, 0) << "nothing was started";
}

TEST_F(RealSenseCameraTest, ADeviceWithoutDepthSensorIsUnavailable) {
  fake::state().has_depth_sensor = false;
  auto camera = RealSenseCamera::Open(config_);
  EXPECT_EQ(camera.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(camera.status().message(), HasSubstr("Could not find requested sensor type"));
  EXPECT_EQ(fake::state().stops, 1);
}

TEST_F(RealSenseCameraTest, AFramesetWithoutColourIsUnavailable) {
  fake::state().drop_color_frame = true;
  config_.warmup_frames = 0;
  auto camera = RealSenseCamera::Open(config_);
  ASSERT_TRUE(camera.ok()) << camera.status();
  auto c = (*camera)->Capture(SE3());
  EXPECT_EQ(c.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(c.status().message(), HasSubstr("colour"));
}

TEST_F(RealSenseCameraTest, AnInvalidConfigIsRejectedBeforeTouchingTheDevice) {
  config_.width = 0;
  auto camera = RealSenseCamera::Open(config_);
  EXPECT_EQ(camera.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(fake::state().starts, 0);
}

TEST_F(RealSenseCameraTest, TheDestructorStopsThePipeline) {
  {
    auto camera = RealSenseCamera::Open(config_);
    ASSERT_TRUE(camera.ok()) << camera.status();
    EXPECT_EQ(fake::state().stops, 0);
  }
  EXPECT_EQ(fake::state().stops, 1);
  EXPECT_FALSE(fake::state().streaming);
}

}  // namespace
}  // namespace ngf::bridges
