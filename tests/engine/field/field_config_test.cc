#include "ngf/field/field_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "field_test_util.h"
#include "ngf/field/feature_planes.h"
#include "ngf/field/field.h"
#include "ngf/field/mlp.h"

namespace ngf::field {
namespace {

using ::testing::HasSubstr;

TEST(FieldConfigTest, GraspNetBoundsAreEnlargedInFloat32) {
  const FieldConfig c;  // the ActiveNGF GraspNet defaults
  ASSERT_TRUE(c.Validate().ok());
  const Bounds3f b = c.EnlargedBounds();
  EXPECT_EQ(b.min, Vec3f(-0.5f, -0.5f, -0.01f));
  // (int(1.0 / 0.05) + 1)·0.05 − 0.5 and (int(0.31 / 0.05) + 1)·0.05 − 0.01 in float32 (the +1
  // is added although 1.0 divides evenly). These are the exact float32 results PyTorch gives.
  EXPECT_EQ(b.max.x(), 0.550000072f);
  EXPECT_EQ(b.max.y(), 0.550000072f);
  EXPECT_EQ(b.max.z(), 0.340000004f);
}

TEST(FieldConfigTest, GraspNetPlaneShapes) {
  const FieldConfig c;
  EXPECT_EQ(c.GridShape(c.coarse_res_m), Vec3i(21, 21, 7));
  EXPECT_EQ(c.GridShape(c.fine_res_m), Vec3i(210, 210, 70));
  const NeuralGraspnessField field = testing::MakeField(c);
  size_t total = 0;
  for (int b = 0; b < kNumBranches; ++b) {
    const FeaturePlanes& p = field.planes(b);
    EXPECT_EQ(p.shape(PlaneIndex(0, kXY)), (PlaneShape{21, 21})) << BranchName(b);
    EXPECT_EQ(p.shape(PlaneIndex(0, kXZ)), (PlaneShape{21, 7})) << BranchName(b);
    EXPECT_EQ(p.shape(PlaneIndex(0, kYZ)), (PlaneShape{21, 7})) << BranchName(b);
    EXPECT_EQ(p.shape(PlaneIndex(1, kXY)), (PlaneShape{210, 210})) << BranchName(b);
    EXPECT_EQ(p.shape(PlaneIndex(1, kXZ)), (PlaneShape{210, 70})) << BranchName(b);
    EXPECT_EQ(p.shape(PlaneIndex(1, kYZ)), (PlaneShape{210, 70})) << BranchName(b);
    // 32·(210·210 + 2·210·70) fine + 32·(21·21 + 2·21·7) coarse.
    EXPECT_EQ(p.num_values(), 2352000u + 23520u);
    EXPECT_EQ(p.plane_offset(PlaneIndex(1, kXY)), 441u + 147u + 147u);
    total += p.num_values();
  }
  EXPECT_EQ(total, 7126560u);  // "about 7.1 M floats" (reference §1)
  EXPECT_EQ(field.num_params(), total + 2 * Mlp::NumParams(1) + Mlp::NumParams(3) + 1);
  EXPECT_EQ(field.beta(), 10.0f);
}

TEST(FieldConfigTest, SmallConfigShapes) {
  const FieldConfig c = testing::SmallConfig();
  EXPECT_EQ(c.GridShape(c.coarse_res_m), Vec3i(7, 4, 2));
  EXPECT_EQ(c.GridShape(c.fine_res_m), Vec3i(26, 18, 8));
  const NeuralGraspnessField f = testing::MakeField(c);
  EXPECT_EQ(f.planes(kAppearanceBranch).grid(0), Vec3i(6, 4, 2));
  EXPECT_EQ(f.planes(kAppearanceBranch).grid(1), Vec3i(21, 15, 6));
  EXPECT_EQ(f.planes(kGraspnessBranch).grid(1), Vec3i(26, 18, 8));
}

TEST(FieldConfigTest, EnlargementAlwaysAddsOneStep) {
  FieldConfig c;
  c.bounds_W = Bounds3f(Vec3f(0, 0, 0), Vec3f(0.5f, 0.25f, 0.125f));
  c.bound_dividable_m = 0.125f;  // exact in binary: 4, 2, 1 steps → 5, 3, 2
  const Bounds3f b = c.EnlargedBounds();
  EXPECT_EQ(b.max, Vec3f(0.625f, 0.375f, 0.25f));
}

absl::Status ValidateWith(void (*edit)(FieldConfig&)) {
  FieldConfig c;
  edit(c);
  return c.Validate();
}

TEST(FieldConfigTest, ErrorsNameTheFieldAndValue) {
  struct Case {
    void (*edit)(FieldConfig&);
    const char* field;
    const char* value;
  };
  const Case cases[] = {
      {[](FieldConfig& c) { c.fine_res_m = -1; }, "fine_res_m", "-1"},
      {[](FieldConfig& c) { c.coarse_res_m = 0; }, "coarse_res_m", "0"},
      {[](FieldConfig& c) { c.color_fine_res_m = NAN; }, "color_fine_res_m", "nan"},
      {[](FieldConfig& c) { c.color_coarse_res_m = 2.0f; }, "color_coarse_res_m", "2"},
      {[](FieldConfig& c) { c.bound_dividable_m = -0.05f; }, "bound_dividable_m", "-0.05"},
      {[](FieldConfig& c) { c.channels = 16; }, "channels", "16"},
      {[](FieldConfig& c) { c.init_std = -0.5f; }, "init_std", "-0.5"},
      {[](FieldConfig& c) { c.beta_init = 0; }, "beta_init", "0"},
      {[](FieldConfig& c) { c.bounds_W.max.z() = -0.5f; }, "bounds_W axis z", "-0.5"},
      {[](FieldConfig& c) { c.fine_res_m = 1e-7f; }, "fine_res_m", "1e-07"},
  };
  for (const Case& k : cases) {
    const absl::Status s = ValidateWith(k.edit);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << k.field;
    EXPECT_THAT(std::string(s.message()), HasSubstr(k.field));
    EXPECT_THAT(std::string(s.message()), HasSubstr(k.value));
  }
  FieldConfig bad;
  bad.fine_res_m = -1;
  EXPECT_FALSE(NeuralGraspnessField::Create(bad).ok());
}

TEST(FieldConfigTest, NumPlaneValuesCountsEveryPlaneOfTheField) {
  FieldConfig c = testing::SmallConfig(0.01f);
  c.color_fine_res_m = 0.02f;  // the appearance branch on its own resolution
  const NeuralGraspnessField f = testing::MakeField(c);
  uint64_t total = 0;
  for (int b = 0; b < kNumBranches; ++b) total += f.planes(b).num_values();
  EXPECT_EQ(c.NumPlaneValues(), total);
}

TEST(FieldInitTest, PlanesAreNormalAndDecodersPyTorchUniform) {
  const NeuralGraspnessField f = testing::MakeField(testing::SmallConfig(0.01f));
  for (int b = 0; b < kNumBranches; ++b) {
    double s = 0, s2 = 0;
    const auto d = f.planes(b).data();
    for (float v : d) {
      s += v;
      s2 += double(v) * v;
    }
    const double mean = s / d.size(), sd = std::sqrt(s2 / d.size() - mean * mean);
    EXPECT_NEAR(mean, 0.0, 5e-4) << BranchName(b);
    EXPECT_NEAR(sd, 0.01, 5e-4) << BranchName(b);

    const Mlp& m = f.decoder(b);
    EXPECT_EQ(m.out_dim(), HeadDim(b));
    const struct {
      int begin, end;
      double bound;
    } layers[] = {{Mlp::kW1Offset, Mlp::kW2Offset, 1 / 8.0},
                  {Mlp::kW2Offset, Mlp::kW3Offset, 1 / 4.0},
                  {Mlp::kW3Offset, m.num_params(), 1 / 4.0}};
    for (const auto& l : layers) {
      double max_abs = 0;
      for (int i = l.begin; i < l.end; ++i) {
        EXPECT_LE(std::abs(m.params()[i]), l.bound);
        max_abs = std::max(max_abs, double(std::abs(m.params()[i])));
      }
      if (l.end - l.begin > 100) {  // really uniform, not 0
        EXPECT_GT(max_abs, 0.9 * l.bound);
      }
    }
  }
}

TEST(FieldInitTest, SeedDeterminesValues) {
  const NeuralGraspnessField a = testing::MakeField(testing::SmallConfig(0.01f, 5));
  const NeuralGraspnessField b = testing::MakeField(testing::SmallConfig(0.01f, 5));
  const NeuralGraspnessField c = testing::MakeField(testing::SmallConfig(0.01f, 6));
  for (int k = 0; k < kNumBranches; ++k) {
    EXPECT_TRUE(testing::BitEqual(a.planes(k).data(), b.planes(k).data()));
    EXPECT_TRUE(testing::BitEqual(a.decoder(k).params(), b.decoder(k).params()));
    EXPECT_FALSE(testing::BitEqual(a.planes(k).data(), c.planes(k).data()));
    EXPECT_FALSE(testing::BitEqual(a.decoder(k).params(), c.decoder(k).params()));
  }
  // The three sets use different streams.
  EXPECT_NE(a.planes(0).data()[0], a.planes(2).data()[0]);
}

}  // namespace
}  // namespace ngf::field
