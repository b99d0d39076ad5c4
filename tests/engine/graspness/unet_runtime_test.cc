// ngf's runtime for the shipped network's architecture (graspness/unet_runtime.h) against its
// reference, OpenCV DNN, on every kernel ISA the host runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/core/se3.h"
#include "ngf/graspness/model_input.h"
#include "ngf/graspness/onnx_model.h"
#include "testing/isa.h"
#include "testing/test_paths.h"

namespace ngf::graspness {
namespace {

std::unique_ptr<OnnxGraspnessModel> LoadWith(const std::string& path, GraspnessRuntime runtime) {
  OnnxGraspnessConfig config;
  config.runtime = runtime;
  auto model = OnnxGraspnessModel::Load(path, config);
  EXPECT_TRUE(model.ok()) << model.status();
  return model.ok() ? *std::move(model) : nullptr;
}

// Prepared planes of a view down at a table with boxes of several heights and a hole, w × h.
std::vector<float> ViewPlanes(int w, int h, uint64_t seed) {
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics{w, h, 0.9 * w, 0.9 * w, 0.5 * (w - 1), 0.5 * (h - 1)};
  f.T_W_C = LookAt(Vec3d(0.05, -0.03, 0.5), Vec3d(0, 0, 0), Vec3d::UnitY());
  f.depth_m = DepthImage(w, h, 1, 0.5f);
  Rng rng(seed);
  for (int b = 0; b < 4; ++b) {
    const int u0 = static_cast<int>(rng.Uniform(0, w - 4)),
              v0 = static_cast<int>(rng.Uniform(0, h - 4));
    const int bw = 2 + static_cast<int>(rng.Uniform(0, w / 3)),
              bh = 2 + static_cast<int>(rng.Uniform(0, h / 3));
    const float top = static_cast<float>(0.5 - rng.Uniform(0.02, 0.15));
    for (int v = v0; v < std::min(h, v0 + bh); ++v) {
      for (int u = u0; u < std::min(w, u0 + bw); ++u) {
        f.depth_m.at(u, v) = top + 0.0004f * static_cast<float>(u - u0);
      }
    }
  }
  for (int v = h / 2; v < std::min(h, h / 2 + 3); ++v) {
    for (int u = w / 3; u < std::min(w, w / 3 + 5); ++u) f.depth_m.at(u, v) = 0;
  }
  auto planes = PrepareGraspnessInput(f);
  EXPECT_TRUE(planes.ok()) << planes.status();
  return planes.ok() ? *planes : std::vector<float>{};
}

double MaxDiff(const GraspnessNetworkOutput& a, const GraspnessNetworkOutput& b) {
  if (a.graspness.size() != b.graspness.size() || a.objectness.size() != b.objectness.size() ||
      a.graspness.size() != a.objectness.size()) {
    return INFINITY;
  }
  double d = 0;
  for (size_t i = 0; i < a.graspness.size(); ++i) {
    d = std::max<double>(d, std::abs(a.graspness[i] - b.graspness[i]));
    d = std::max<double>(d, std::abs(a.objectness[i] - b.objectness[i]));
    if (std::isnan(a.graspness[i]) || std::isnan(a.objectness[i])) return INFINITY;
  }
  return d;
}

class UnetRuntimeTest : public testing::IsaTest {};

TEST_P(UnetRuntimeTest, EqualsOpenCvDnnAtEverySize) {
  auto fast = LoadWith(DefaultGraspnessModelPath(), GraspnessRuntime::kAuto);
  auto reference = LoadWith(DefaultGraspnessModelPath(), GraspnessRuntime::kOpenCv);
  ASSERT_TRUE(fast && reference);
  ASSERT_EQ(fast->runtime(), "ngf");
  ASSERT_EQ(reference->runtime(), "opencv");
  // Widths below, at and between the kernels' chunks; the working resolutions of mapping and
  // planning.
  const int sizes[][2] = {{4, 4}, {16, 16}, {20, 12}, {36, 8}, {68, 44}, {160, 92}, {320, 180}};
  uint64_t seed = 1;
  for (const auto& s : sizes) {
    const std::vector<float> planes = ViewPlanes(s[0], s[1], seed++);
    auto a = fast->Run(planes, s[0], s[1]);
    auto b = reference->Run(planes, s[0], s[1]);
    ASSERT_TRUE(a.ok() && b.ok()) << a.status() << b.status();
    EXPECT_LE(MaxDiff(*a, *b), 1e-4) << s[0] << "x" << s[1];
    // Not a vacuous comparison: the view has objects and table.
    const auto [lo, hi] = std::minmax_element(b->objectness.begin(), b->objectness.end());
    if (s[0] >= 68) {
      EXPECT_GT(*hi - *lo, 0.5f) << s[0] << "x" << s[1];
    }
  }
}

TEST_P(UnetRuntimeTest, RepeatedAndConcurrentRunsGiveTheSameBits) {
  auto fast = LoadWith(DefaultGraspnessModelPath(), GraspnessRuntime::kAuto);
  ASSERT_TRUE(fast);
  // Workspaces are reused across sizes: run a size, another, then the first again.
  const std::vector<float> big = ViewPlanes(96, 64, 7), small = ViewPlanes(40, 24, 8);
  auto first = fast->Run(big, 96, 64);
  ASSERT_TRUE(first.ok());
  auto first_small = fast->Run(small, 40, 24);
  ASSERT_TRUE(first_small.ok());
  std::vector<int> same(6, 0);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < same.size(); ++t) {
    threads.emplace_back([&, t] {
      auto again = t % 2 == 0 ? fast->Run(big, 96, 64) : fast->Run(small, 40, 24);
      const GraspnessNetworkOutput& want = t % 2 == 0 ? *first : *first_small;
      same[t] =
          again.ok() && again->graspness == want.graspness && again->objectness == want.objectness;
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(std::count(same.begin(), same.end(), 1), 6);
}

NGF_INSTANTIATE_PER_ISA(UnetRuntimeTest);

TEST(UnetRuntimeFallbackTest, OtherArchitecturesRunOnOpenCvDnn) {
  // A single convolution that keeps the contract (tools/make_contract_test_networks.py).
  const std::string path = testing::TestDataDir() + "/graspness/single_convolution.onnx";
  auto model = LoadWith(path, GraspnessRuntime::kAuto);
  ASSERT_TRUE(model);
  EXPECT_EQ(model->runtime(), "opencv");
  EXPECT_TRUE(model->Run(ViewPlanes(16, 12, 3), 16, 12).ok());
}

TEST(UnetRuntimeFallbackTest, OtherWidthsOfTheArchitectureRunNatively) {
  // The U-Net with widths (4, 8, 12) and random weights and biases.
  const std::string path = testing::TestDataDir() + "/graspness/unet_4_8_12.onnx";
  auto fast = LoadWith(path, GraspnessRuntime::kAuto);
  auto reference = LoadWith(path, GraspnessRuntime::kOpenCv);
  ASSERT_TRUE(fast && reference);
  EXPECT_EQ(fast->runtime(), "ngf");
  const std::vector<float> planes = ViewPlanes(52, 28, 4);
  auto a = fast->Run(planes, 52, 28);
  auto b = reference->Run(planes, 52, 28);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LE(MaxDiff(*a, *b), 1e-4);
}

}  // namespace
}  // namespace ngf::graspness
