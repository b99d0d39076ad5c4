#include "ngf/graspness/onnx_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "ngf/core/se3.h"
#include "ngf/graspness/model_input.h"
#include "ngf/io/npy.h"
#include "testing/test_paths.h"

namespace ngf::graspness {
namespace {

std::string ModelsDir() {
  return std::filesystem::path(DefaultGraspnessModelPath()).parent_path().string();
}

std::vector<float> ReadFloats(const std::string& path, std::vector<size_t>* shape) {
  auto a = io::ReadNpy(path);
  EXPECT_TRUE(a.ok()) << a.status();
  if (!a.ok()) return {};
  EXPECT_EQ(a->dtype, io::NpyDtype::kFloat32) << path;
  *shape = a->shape;
  std::vector<float> v(a->num_elements());
  std::copy_n(reinterpret_cast<const float*>(a->bytes.data()), v.size(), v.data());
  return v;
}

// A camera 0.45 m above the table looking down at a 4 cm box, with a hole in the depth.
RgbdFrame BoxFrame(int width, int height) {
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics{
      width, height, 0.9 * width, 0.9 * width, 0.5 * (width - 1), 0.5 * (height - 1)};
  f.T_W_C = LookAt(Vec3d(0.02, 0.01, 0.45), Vec3d(0, 0, 0), Vec3d::UnitY());
  f.depth_m = DepthImage(width, height, 1, 0.45f);
  for (int v = height / 3; v < 2 * height / 3; ++v) {
    for (int u = width / 3; u < 2 * width / 3; ++u) f.depth_m.at(u, v) = 0.41f;
  }
  f.depth_m.at(width / 2, height / 2) = 0;
  return f;
}

// The model's output on the shipped PyTorch fixture input equals the fixture output.
void ExpectFixture(const OnnxGraspnessModel& model) {
  std::vector<size_t> in_shape, out_shape;
  const std::vector<float> in =
      ReadFloats(ModelsDir() + "/graspness_fcn_fixture_input.npy", &in_shape);
  const std::vector<float> expected =
      ReadFloats(ModelsDir() + "/graspness_fcn_fixture_output.npy", &out_shape);
  ASSERT_EQ(in_shape.size(), 4u);
  ASSERT_EQ(in_shape[1], static_cast<size_t>(kGraspnessInputChannels));
  ASSERT_EQ(out_shape, (std::vector<size_t>{1, 2, in_shape[2], in_shape[3]}));
  const int h = static_cast<int>(in_shape[2]), w = static_cast<int>(in_shape[3]);
  auto out = model.Run(in, w, h);
  ASSERT_TRUE(out.ok()) << out.status();
  const size_t n = static_cast<size_t>(w) * h;
  double max_err = 0;
  for (size_t i = 0; i < n; ++i) {
    max_err = std::max<double>(max_err, std::abs(out->graspness[i] - expected[i]));
    max_err = std::max<double>(max_err, std::abs(out->objectness[i] - expected[n + i]));
  }
  EXPECT_LE(max_err, 1e-4);
  // The fixture is a real view: the test would not pass on a constant output.
  const auto [lo, hi] = std::minmax_element(expected.begin(), expected.begin() + n);
  EXPECT_GT(*hi - *lo, 0.05f);
}

TEST(OnnxGraspnessModelTest, ShippedModelEqualsThePyTorchFixture) {
  for (GraspnessRuntime runtime : {GraspnessRuntime::kAuto, GraspnessRuntime::kOpenCv}) {
    OnnxGraspnessConfig config;
    config.runtime = runtime;
    auto model = OnnxGraspnessModel::Load(DefaultGraspnessModelPath(), config);
    ASSERT_TRUE(model.ok()) << model.status();
    EXPECT_EQ((*model)->runtime(), runtime == GraspnessRuntime::kAuto ? "ngf" : "opencv");
    SCOPED_TRACE((*model)->runtime());
    ExpectFixture(**model);
  }
}

TEST(OnnxGraspnessModelTest, PredictPadsCropsAndMasksLikeTheRawNetwork) {
  auto model = OnnxGraspnessModel::Load(DefaultGraspnessModelPath());
  ASSERT_TRUE(model.ok()) << model.status();
  const RgbdFrame f = BoxFrame(66, 43);  // neither side a multiple of 4
  auto g = (*model)->Predict(f);
  ASSERT_TRUE(g.ok()) << g.status();
  ASSERT_EQ(g->width(), 66);
  ASSERT_EQ(g->height(), 43);
  // The same by hand: prepared planes zero-padded to 68 × 44, the raw network, cropped.
  auto planes = PrepareGraspnessInput(f);
  ASSERT_TRUE(planes.ok());
  std::vector<float> padded(static_cast<size_t>(kGraspnessInputChannels) * 68 * 44, 0.0f);
  for (int c = 0; c < kGraspnessInputChannels; ++c) {
    for (int v = 0; v < 43; ++v) {
      for (int u = 0; u < 66; ++u) {
        padded[(c * 44 + v) * 68 + u] = (*planes)[(c * 43 + v) * 66 + u];
      }
    }
  }
  auto raw = (*model)->Run(padded, 68, 44);
  ASSERT_TRUE(raw.ok()) << raw.status();
  for (int v = 0; v < 43; ++v) {
    for (int u = 0; u < 66; ++u) {
      const size_t i = v * 68 + u;
      const float expected =
          f.depth_m.at(u, v) > 0 && raw->objectness[i] >= 0.5f
              ? (raw->graspness[i] > 0 ? std::min(raw->graspness[i], 1.0f) : 0.0f)
              : 0.0f;
      ASSERT_EQ(g->at(u, v), expected) << u << "," << v;
    }
  }
  EXPECT_EQ(g->at(33, 21), 0.0f);  // the hole in the depth
}

TEST(OnnxGraspnessModelTest, WideFramesRunAtTheWorkingResolution) {
  OnnxGraspnessConfig wide;
  wide.working_width = 64;
  auto model = OnnxGraspnessModel::Load(DefaultGraspnessModelPath(), wide);
  ASSERT_TRUE(model.ok()) << model.status();
  OnnxGraspnessConfig native_config;
  native_config.working_width = 0;
  auto native = OnnxGraspnessModel::Load(DefaultGraspnessModelPath(), native_config);
  ASSERT_TRUE(native.ok()) << native.status();
  const RgbdFrame f = BoxFrame(132, 88);  // 132 > 1.5 · 64: decimated by round(132 / 64) = 2
  auto g = (*model)->Predict(f);
  ASSERT_TRUE(g.ok()) << g.status();
  ASSERT_EQ(g->width(), 132);
  // By hand: the pixel nearest each 2 × 2 block's centre, with its own ray.
  RgbdFrame small;
  auto K = f.intrinsics.Downsampled(2);
  ASSERT_TRUE(K.ok());
  small.intrinsics = *K;
  small.intrinsics.cx = (f.intrinsics.cx - 1) / 2;  // the ray of pixel 2u + 1 (DecimateFrame)
  small.intrinsics.cy = (f.intrinsics.cy - 1) / 2;
  small.T_W_C = f.T_W_C;
  small.depth_m = DepthImage(66, 44, 1, 0.0f);
  for (int v = 0; v < 44; ++v) {
    for (int u = 0; u < 66; ++u) small.depth_m.at(u, v) = f.depth_m.at(2 * u + 1, 2 * v + 1);
  }
  auto gs = (*native)->Predict(small);
  ASSERT_TRUE(gs.ok()) << gs.status();
  for (int v = 0; v < 88; ++v) {
    for (int u = 0; u < 132; ++u) {
      const float expected = f.depth_m.at(u, v) > 0 ? gs->at(u / 2, v / 2) : 0.0f;
      ASSERT_EQ(g->at(u, v), expected) << u << "," << v;
    }
  }
  // A frame at most 1.5 × the working width runs natively.
  auto same = (*model)->Predict(BoxFrame(96, 64));
  auto same_native = (*native)->Predict(BoxFrame(96, 64));
  ASSERT_TRUE(same.ok() && same_native.ok());
  EXPECT_TRUE(std::equal(same->data(), same->data() + 96 * 64, same_native->data()));
}

// OpenCV DNN's pool of networks (ngf's runtime has its own test in unet_runtime_test.cc).
TEST(OnnxGraspnessModelTest, ConcurrentCallersGetTheSerialResult) {
  OnnxGraspnessConfig config;
  config.max_networks = 2;
  config.runtime = GraspnessRuntime::kOpenCv;
  auto model = OnnxGraspnessModel::Load(DefaultGraspnessModelPath(), config);
  ASSERT_TRUE(model.ok()) << model.status();
  // Two shapes, so the pool also hands networks across shapes.
  const std::vector<RgbdFrame> frames = {BoxFrame(64, 48), BoxFrame(80, 44), BoxFrame(64, 48),
                                         BoxFrame(80, 44)};
  std::vector<FloatImage> serial;
  for (const RgbdFrame& f : frames) {
    auto g = (*model)->Predict(f);
    ASSERT_TRUE(g.ok()) << g.status();
    serial.push_back(*g);
  }
  std::vector<std::thread> threads;
  std::vector<int> mismatches(frames.size() * 3, 0);
  for (size_t t = 0; t < mismatches.size(); ++t) {
    threads.emplace_back([&, t] {
      const size_t k = t % frames.size();
      auto g = (*model)->Predict(frames[k]);
      const size_t n = static_cast<size_t>(serial[k].width()) * serial[k].height();
      if (!g.ok() || !std::equal(g->data(), g->data() + n, serial[k].data())) mismatches[t] = 1;
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(std::count(mismatches.begin(), mismatches.end(), 1), 0);
  EXPECT_LE((*model)->networks_built(), 2);
}

TEST(OnnxGraspnessModelTest, MissingFileIsNamed) {
  auto model = OnnxGraspnessModel::Load("/nonexistent/dir/graspness.onnx");
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.status().code(), absl::StatusCode::kNotFound) << model.status();
  EXPECT_NE(model.status().message().find("/nonexistent/dir/graspness.onnx"), std::string::npos)
      << model.status();
}

TEST(OnnxGraspnessModelTest, MalformedFilesAreNamed) {
  const std::string dir = testing::MakeTempDir();
  const std::string garbage = dir + "/garbage.onnx";
  testing::WriteFileBytes(garbage, "this is not a protobuf \x01\x02\x03");
  const std::string empty = dir + "/empty.onnx";
  testing::WriteFileBytes(empty, "");
  // A real network cut in half.
  const std::string whole = testing::ReadFileBytes(DefaultGraspnessModelPath());
  ASSERT_FALSE(whole.empty());
  const std::string truncated = dir + "/truncated.onnx";
  testing::WriteFileBytes(truncated, whole.substr(0, whole.size() / 2));
  for (const std::string& path : {garbage, empty, truncated}) {
    auto model = OnnxGraspnessModel::Load(path);
    ASSERT_FALSE(model.ok()) << path;
    EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument) << model.status();
    EXPECT_NE(model.status().message().find(path), std::string::npos) << model.status();
  }
}

TEST(OnnxGraspnessModelTest, NetworksBreakingTheContractAreRefused) {
  // tools/make_contract_test_networks.py
  for (const char* name :
       {"three_input_channels", "one_output_channel", "half_resolution_output"}) {
    const std::string path = testing::TestDataDir() + "/graspness/" + name + ".onnx";
    auto model = OnnxGraspnessModel::Load(path);
    ASSERT_FALSE(model.ok()) << name;
    EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument) << model.status();
    EXPECT_NE(model.status().message().find(path), std::string::npos) << model.status();
  }
}

TEST(OnnxGraspnessModelTest, RunRefusesWrongSizesAndConfigIsChecked) {
  auto model = OnnxGraspnessModel::Load(DefaultGraspnessModelPath());
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_FALSE((*model)->Run(std::vector<float>(5 * 18 * 16), 18, 16).ok());  // 18 % 4 != 0
  EXPECT_FALSE((*model)->Run(std::vector<float>(5 * 16 * 15), 16, 16).ok());  // too few values
  OnnxGraspnessConfig bad;
  bad.objectness_threshold = 1.5;
  auto refused = OnnxGraspnessModel::Load(DefaultGraspnessModelPath(), bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("objectness_threshold"), std::string::npos);
  bad = {};
  bad.max_networks = -1;
  EXPECT_FALSE(OnnxGraspnessModel::Load(DefaultGraspnessModelPath(), bad).ok());
}

}  // namespace
}  // namespace ngf::graspness
