#include "ngf/core/rgbd_frame.h"

#include <gtest/gtest.h>

namespace ngf {
namespace {

RgbdFrame Numbered(int w, int h) {
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics{w, h, 100.0, 100.0, 0.5 * (w - 1), 0.5 * (h - 1)};
  f.depth_m = DepthImage(w, h, 1, 0.0f);
  f.rgb = ColorImage(w, h, 3, 0);
  f.label = LabelImage(w, h, 1, 0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      f.depth_m.at(u, v) = 0.001f * (v * w + u);
      for (int c = 0; c < 3; ++c) f.rgb.at(u, v, c) = static_cast<uint8_t>((u + v + c) % 256);
      f.label.at(u, v) = static_cast<uint8_t>(u % 7);
    }
  }
  return f;
}

TEST(DecimateFrameTest, TakesTheBlockCentrePixelAtDownsampledIntrinsics) {
  const RgbdFrame f = Numbered(13, 9);
  for (int factor : {1, 2, 3}) {
    auto d = DecimateFrame(f, factor);
    ASSERT_TRUE(d.ok()) << d.status();
    auto K = f.intrinsics.Downsampled(factor);
    ASSERT_TRUE(K.ok());
    EXPECT_EQ(d->intrinsics.width, K->width);
    EXPECT_EQ(d->intrinsics.fx, K->fx);
    if (factor % 2 == 1) {
      EXPECT_DOUBLE_EQ(d->intrinsics.cx, K->cx);
    }
    ASSERT_EQ(d->depth_m.width(), 13 / factor);
    ASSERT_EQ(d->depth_m.height(), 9 / factor);
    for (int v = 0; v < d->depth_m.height(); ++v) {
      for (int u = 0; u < d->depth_m.width(); ++u) {
        const int su = factor * u + factor / 2, sv = factor * v + factor / 2;
        ASSERT_EQ(d->depth_m.at(u, v), f.depth_m.at(su, sv));
        ASSERT_EQ(d->label.at(u, v), f.label.at(su, sv));
        ASSERT_EQ(d->rgb.at(u, v, 2), f.rgb.at(su, sv, 2));
        // The coarse pixel's ray is the sampled pixel's.
        ASSERT_NEAR((u - d->intrinsics.cx) / d->intrinsics.fx,
                    (su - f.intrinsics.cx) / f.intrinsics.fx, 1e-12);
        ASSERT_NEAR((v - d->intrinsics.cy) / d->intrinsics.fy,
                    (sv - f.intrinsics.cy) / f.intrinsics.fy, 1e-12);
      }
    }
  }
}

TEST(DecimateFrameTest, EmptyImagesStayEmptyAndBadInputIsRefused) {
  RgbdFrame f = Numbered(8, 6);
  f.rgb = ColorImage();
  f.label = LabelImage();
  auto d = DecimateFrame(f, 2);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_TRUE(d->rgb.empty());
  EXPECT_TRUE(d->label.empty());
  EXPECT_FALSE(DecimateFrame(f, 0).ok());
  f.depth_m = DepthImage(5, 5, 1, 0.0f);  // does not match the intrinsics
  EXPECT_FALSE(DecimateFrame(f, 2).ok());
}

}  // namespace
}  // namespace ngf
