#include "ngf/io/image_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "testing/test_paths.h"

namespace ngf::io {
namespace {

using ::testing::HasSubstr;

// ---- A minimal PNG encoder (stored, uncompressed deflate) so the tests check
// the on-disk channel and byte order independently of OpenCV.

uint32_t Crc32(const std::string& bytes) {
  uint32_t crc = 0xffffffffu;
  for (unsigned char c : bytes) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xffffffffu;
}

void AppendBE32(std::string* s, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) s->push_back(static_cast<char>((v >> shift) & 0xff));
}

void AppendChunk(std::string* png, const std::string& type, const std::string& data) {
  AppendBE32(png, static_cast<uint32_t>(data.size()));
  const std::string body = type + data;
  png->append(body);
  AppendBE32(png, Crc32(body));
}

// `rows` holds the raw scanlines (without filter bytes); colour_type 0 = grey, 2 = RGB.
std::string MakePng(int width, int height, int bit_depth, int colour_type,
                    const std::vector<std::string>& rows) {
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  AppendBE32(&ihdr, static_cast<uint32_t>(width));
  AppendBE32(&ihdr, static_cast<uint32_t>(height));
  ihdr.push_back(static_cast<char>(bit_depth));
  ihdr.push_back(static_cast<char>(colour_type));
  ihdr.append(3, '\0');
  AppendChunk(&png, "IHDR", ihdr);
  std::string raw;
  for (const std::string& r : rows) raw += '\0' + r;  // filter type 0
  std::string z = "\x78\x01";
  z.push_back('\x01');  // final stored block
  const uint16_t len = static_cast<uint16_t>(raw.size());
  z.push_back(static_cast<char>(len & 0xff));
  z.push_back(static_cast<char>(len >> 8));
  z.push_back(static_cast<char>(~len & 0xff));
  z.push_back(static_cast<char>((~len >> 8) & 0xff));
  z += raw;
  uint32_t a = 1, b = 0;
  for (unsigned char c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  AppendBE32(&z, (b << 16) | a);
  AppendChunk(&png, "IDAT", z);
  AppendChunk(&png, "IEND", "");
  return png;
}

TEST(ImageIoTest, DepthRoundTripAtMillimetrePrecision) {
  const std::string path = testing::MakeTempDir() + "/depth.png";
  const int w = 64, h = 48;
  DepthImage depth(w, h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) depth.at(u, v) = 0.2f + 0.0003731f * static_cast<float>(u + w * v);
  }
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<std::pair<float, float>> special = {
      {0.0f, 0.0f},    {std::nanf(""), 0.0f}, {inf, 0.0f},       {-inf, 0.0f},
      {-0.5f, 0.0f},   {65.535f, 0.0f},       {70.0f, 0.0f},     {65.534f, 65.534f},
      {0.0004f, 0.0f}, {0.0006f, 0.001f},     {1.2344f, 1.234f}, {0.45049f, 0.450f}};
  for (size_t i = 0; i < special.size(); ++i) depth.at(static_cast<int>(i), 0) = special[i].first;
  ASSERT_TRUE(WriteDepthPng(path, depth).ok());
  auto read = ReadDepthPng(path);
  ASSERT_TRUE(read.ok()) << read.status();
  ASSERT_EQ(read->width(), w);
  ASSERT_EQ(read->height(), h);
  ASSERT_EQ(read->channels(), 1);
  for (size_t i = 0; i < special.size(); ++i) {
    EXPECT_FLOAT_EQ(read->at(static_cast<int>(i), 0), special[i].second) << special[i].first;
  }
  for (int v = 1; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float got = read->at(u, v);
      EXPECT_LE(std::abs(got - depth.at(u, v)), 0.0005f + 1e-6f);
      // Stored values are whole millimetres.
      const double mm = static_cast<double>(got) * 1000.0;
      EXPECT_NEAR(mm, std::round(mm), 1e-4);
    }
  }
  // Writing what was read reproduces it exactly.
  ASSERT_TRUE(WriteDepthPng(path, *read).ok());
  EXPECT_EQ(*ReadDepthPng(path), *read);
}

TEST(ImageIoTest, DepthReadsGraspNetStyle16BitBigEndianPng) {
  const std::string path = testing::MakeTempDir() + "/gn_depth.png";
  // Two pixels: 451 mm (0x01c3) and 0 (invalid); PNG samples are big-endian.
  ngf::testing::WriteFileBytes(path, MakePng(2, 1, 16, 0, {std::string("\x01\xc3\x00\x00", 4)}));
  auto d = ReadDepthPng(path);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_FLOAT_EQ(d->at(0, 0), 0.451f);
  EXPECT_EQ(d->at(1, 0), 0.0f);
}

TEST(ImageIoTest, ColourIsRgbInMemoryAndOnDisk) {
  const std::string dir = testing::MakeTempDir();
  // A hand-made RGB PNG (red, blue) reads as RGB.
  ngf::testing::WriteFileBytes(dir + "/rb.png",
                               MakePng(2, 1, 8, 2, {std::string("\xff\x00\x00\x00\x00\xff", 6)}));
  auto rb = ReadColorPng(dir + "/rb.png");
  ASSERT_TRUE(rb.ok()) << rb.status();
  EXPECT_EQ(rb->at(0, 0, 0), 255);
  EXPECT_EQ(rb->at(0, 0, 2), 0);
  EXPECT_EQ(rb->at(1, 0, 0), 0);
  EXPECT_EQ(rb->at(1, 0, 2), 255);

  ColorImage rgb(31, 17, 3);
  for (int v = 0; v < rgb.height(); ++v) {
    for (int u = 0; u < rgb.width(); ++u) {
      rgb.at(u, v, 0) = static_cast<uint8_t>(8 * u);
      rgb.at(u, v, 1) = static_cast<uint8_t>(15 * v);
      rgb.at(u, v, 2) = static_cast<uint8_t>(u * v);
    }
  }
  ASSERT_TRUE(WriteColorPng(dir + "/c.png", rgb).ok());
  auto back = ReadColorPng(dir + "/c.png");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, rgb);
}

TEST(ImageIoTest, LabelRoundTrip) {
  const std::string path = testing::MakeTempDir() + "/label.png";
  LabelImage labels(16, 16);
  for (int i = 0; i < 256; ++i) labels.at(i % 16, i / 16) = static_cast<uint8_t>(i);
  ASSERT_TRUE(WriteLabelPng(path, labels).ok());
  auto back = ReadLabelPng(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, labels);
}

TEST(ImageIoTest, U16RoundTripIsRawAndChecksTheKind) {
  Image<uint16_t> image(7, 5, 1);
  for (int i = 0; i < 35; ++i) image.at(i % 7, i / 7) = static_cast<uint16_t>(i * 1871 + 3);
  image.at(6, 4) = 65535;
  auto png = EncodeU16Png(image);
  ASSERT_TRUE(png.ok()) << png.status();
  auto back = DecodeU16Png(*png, "u16.png");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, image);
  auto colour = EncodeColorPng(ColorImage(4, 4, 3));
  ASSERT_TRUE(colour.ok());
  auto wrong = DecodeU16Png(*colour, "c.png");
  EXPECT_EQ(wrong.status().message(),
            "c.png: expected a 16-bit single-channel PNG, found 8-bit 3-channel");
  EXPECT_THAT(DecodeU16Png("junk", "j.png").status().message(), HasSubstr("not a PNG"));
  EXPECT_THAT(EncodeU16Png(Image<uint16_t>(2, 2, 3)).status().message(),
              HasSubstr("must have 1 channel(s), has 3"));
}

TEST(ImageIoTest, ErrorsNameThePathAndTheProblem) {
  const std::string dir = testing::MakeTempDir();
  auto missing = ReadDepthPng(dir + "/nope.png");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(missing.status().message(), dir + "/nope.png: file not found");
  EXPECT_EQ(ReadColorPng(dir + "/nope.png").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ReadLabelPng(dir + "/nope.png").status().code(), absl::StatusCode::kNotFound);

  ASSERT_TRUE(WriteColorPng(dir + "/c.png", ColorImage(4, 4, 3)).ok());
  ASSERT_TRUE(WriteDepthPng(dir + "/d.png", DepthImage(4, 4, 1, 0.5f)).ok());
  auto r = ReadDepthPng(dir + "/c.png");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            dir +
                "/c.png: expected a 16-bit single-channel depth PNG (millimetres), found "
                "8-bit 3-channel");
  auto l = ReadLabelPng(dir + "/d.png");
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().message(),
            dir + "/d.png: expected an 8-bit single-channel label PNG, found 16-bit 1-channel");
  auto c = ReadColorPng(dir + "/d.png");
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.status().message(), HasSubstr("found 16-bit 1-channel"));

  ngf::testing::WriteFileBytes(dir + "/junk.png", "this is not a png");
  auto junk = ReadColorPng(dir + "/junk.png");
  ASSERT_FALSE(junk.ok());
  EXPECT_THAT(junk.status().message(), HasSubstr(dir + "/junk.png: not a PNG file"));

  absl::Status s = WriteDepthPng(dir + "/x.png", DepthImage(4, 4, 3));
  EXPECT_THAT(s.message(), HasSubstr("x.png: depth image must have 1 channel(s), has 3"));
  s = WriteColorPng(dir + "/x.png", ColorImage());
  EXPECT_THAT(s.message(), HasSubstr("x.png: colour image is empty"));
  s = WriteLabelPng(dir + "/no/dir/l.png", LabelImage(2, 2));
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("/no/dir/l.png"));
}

TEST(ImageIoTest, FloatColormap) {
  const std::string path = testing::MakeTempDir() + "/map.png";
  FloatImage img(11, 1);
  for (int u = 0; u < 10; ++u) img.at(u, 0) = 0.1f * static_cast<float>(u) * 2.0f - 0.5f;
  img.at(10, 0) = std::nanf("");
  ASSERT_TRUE(WriteFloatColormapPng(path, img, -0.5f, 1.5f).ok());
  auto c = ReadColorPng(path);
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(c->width(), 11);
  // Low end dark blue-violet, red channel rising towards the top of the range.
  EXPECT_EQ(c->at(0, 0, 0), 48);
  EXPECT_EQ(c->at(0, 0, 1), 18);
  EXPECT_EQ(c->at(0, 0, 2), 59);
  EXPECT_GT(c->at(9, 0, 0), 200);
  EXPECT_LT(c->at(9, 0, 2), 100);
  EXPECT_GT(c->at(4, 0, 1), 200);  // the middle is green
  // NaN is black.
  EXPECT_EQ(c->at(10, 0, 0) + c->at(10, 0, 1) + c->at(10, 0, 2), 0);
  EXPECT_FALSE(WriteFloatColormapPng(path, img, 1.0f, 1.0f).ok());
  EXPECT_FALSE(WriteFloatColormapPng(path, FloatImage(2, 2, 2), 0.0f, 1.0f).ok());
}

}  // namespace
}  // namespace ngf::io
