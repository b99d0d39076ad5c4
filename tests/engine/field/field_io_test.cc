#include "ngf/field/field_io.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "field_test_util.h"

namespace ngf::field {
namespace {

using testing::BitEqual;
using testing::MakeField;
using testing::RandomPoints;
using testing::RandomVector;
using testing::SmallConfig;

void TrainSteps(NeuralGraspnessField* field, SparseAdam* adam, uint64_t seed, int steps) {
  BatchContext ctx(*field, 1);
  FieldGradients g(*field);
  Rng rng(seed);
  for (int s = 0; s < steps; ++s) {
    const std::vector<Vec3f> pts = RandomPoints(rng, 500, field->bounds_W());
    const std::vector<float> gs = RandomVector(rng, pts.size()),
                             gc = RandomVector(rng, 3 * pts.size()),
                             gg = RandomVector(rng, pts.size());
    ASSERT_TRUE(BackwardBatch(*field, pts, kAllHeads, {gs, gc, gg}, &ctx, &g).ok());
    g.beta_grad() = 0.2f;
    adam->Step(g, field);
    g.Clear();
  }
}

void ExpectSameState(const NeuralGraspnessField& a, const SparseAdam& aa,
                     const NeuralGraspnessField& b, const SparseAdam& ab) {
  for (int k = 0; k < kNumBranches; ++k) {
    EXPECT_TRUE(BitEqual(a.planes(k).data(), b.planes(k).data())) << BranchName(k);
    EXPECT_TRUE(BitEqual(a.decoder(k).params(), b.decoder(k).params())) << BranchName(k);
    EXPECT_TRUE(BitEqual(aa.state().plane_m(k), ab.state().plane_m(k)));
    EXPECT_TRUE(BitEqual(aa.state().plane_v(k), ab.state().plane_v(k)));
    EXPECT_TRUE(BitEqual(aa.state().decoder_m(k), ab.state().decoder_m(k)));
    EXPECT_TRUE(BitEqual(aa.state().decoder_v(k), ab.state().decoder_v(k)));
  }
  EXPECT_EQ(a.beta(), b.beta());
  EXPECT_EQ(aa.state().beta_m(), ab.state().beta_m());
  EXPECT_EQ(aa.state().beta_v(), ab.state().beta_v());
  for (int g = 0; g < kNumParamGroups; ++g) EXPECT_EQ(aa.step(g), ab.step(g));
  EXPECT_EQ(aa.options().lr, ab.options().lr);
}

TEST(FieldIoTest, SaveLoadIsBitExactAndTrainingContinuesIdentically) {
  NeuralGraspnessField a = MakeField(SmallConfig(0.01f, 1));
  AdamOptions o;
  o.lr[kGraspDecoderGroup] = 0.0007f;
  SparseAdam adam_a = *SparseAdam::Create(a, o);
  TrainSteps(&a, &adam_a, 10, 3);

  std::stringstream blob;
  ASSERT_TRUE(SaveFieldState(a, &adam_a, blob).ok());
  // A field built with another seed (different values) and a fresh optimiser.
  NeuralGraspnessField b = MakeField(SmallConfig(0.01f, 99));
  SparseAdam adam_b = *SparseAdam::Create(b);
  ASSERT_TRUE(LoadFieldState(blob, &b, &adam_b).ok());
  ExpectSameState(a, adam_a, b, adam_b);

  TrainSteps(&a, &adam_a, 20, 2);
  TrainSteps(&b, &adam_b, 20, 2);
  ExpectSameState(a, adam_a, b, adam_b);
}

TEST(FieldIoTest, WithoutOptimiserState) {
  NeuralGraspnessField a = MakeField(SmallConfig(0.01f, 1));
  SparseAdam adam_a = *SparseAdam::Create(a);
  TrainSteps(&a, &adam_a, 10, 2);
  std::stringstream blob;
  ASSERT_TRUE(SaveFieldState(a, nullptr, blob).ok());
  NeuralGraspnessField b = MakeField(SmallConfig(0.01f, 2));
  SparseAdam adam_b = *SparseAdam::Create(b);
  TrainSteps(&b, &adam_b, 11, 1);
  ASSERT_TRUE(LoadFieldState(blob, &b, &adam_b).ok());
  for (int k = 0; k < kNumBranches; ++k) {
    EXPECT_TRUE(BitEqual(a.planes(k).data(), b.planes(k).data()));
  }
  EXPECT_EQ(adam_b.step(kDecodersGroup), 0);  // reset
  // A state with an optimiser loads into a field without one too.
  std::stringstream blob2;
  ASSERT_TRUE(SaveFieldState(a, &adam_a, blob2).ok());
  NeuralGraspnessField c = MakeField(SmallConfig(0.01f, 3));
  ASSERT_TRUE(LoadFieldState(blob2, &c, nullptr).ok());
  EXPECT_TRUE(BitEqual(a.decoder(0).params(), c.decoder(0).params()));
}

TEST(FieldIoTest, MismatchesAreNamedAndLeaveTheFieldUnchanged) {
  const NeuralGraspnessField a = MakeField(SmallConfig());
  std::stringstream blob;
  ASSERT_TRUE(SaveFieldState(a, nullptr, blob).ok());
  const std::string bytes = blob.str();

  FieldConfig other = SmallConfig();
  other.fine_res_m = 0.02f;
  NeuralGraspnessField b = MakeField(other);
  const NeuralGraspnessField b0 = b;
  std::stringstream in(bytes);
  absl::Status s = LoadFieldState(in, &b, nullptr);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("fine_res_m stored 0.025, field has 0.02"), absl::string_view::npos)
      << s;
  EXPECT_TRUE(BitEqual(b.planes(0).data(), b0.planes(0).data()));

  FieldConfig bounds = SmallConfig();
  bounds.bounds_W.max.y() = 0.3f;
  NeuralGraspnessField c = MakeField(bounds);
  std::stringstream in2(bytes);
  s = LoadFieldState(in2, &c, nullptr);
  EXPECT_NE(s.message().find("bounds_W.max.y"), absl::string_view::npos) << s;

  // Truncated: DataLoss naming the part, field unchanged.
  NeuralGraspnessField d = MakeField(SmallConfig(0.01f, 5));
  const NeuralGraspnessField d0 = d;
  std::stringstream cut(bytes.substr(0, bytes.size() / 2));
  s = LoadFieldState(cut, &d, nullptr);
  EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(s.message().find("stream ended while reading"), absl::string_view::npos) << s;
  for (int k = 0; k < kNumBranches; ++k)
    EXPECT_TRUE(BitEqual(d.planes(k).data(), d0.planes(k).data()));

  // Bad magic, bad version, bad end marker.
  std::string bad = bytes;
  bad[0] = 'X';
  std::stringstream m(bad);
  EXPECT_NE(LoadFieldState(m, &d, nullptr).message().find("magic"), absl::string_view::npos);
  bad = bytes;
  bad[8] = 7;
  std::stringstream v(bad);
  s = LoadFieldState(v, &d, nullptr);
  EXPECT_NE(s.message().find("version 7 is not supported"), absl::string_view::npos) << s;
  bad = bytes + "x";
  bad[bad.size() - 9] = '?';
  std::stringstream e(bad);
  EXPECT_NE(LoadFieldState(e, &d, nullptr).message().find("end marker"), absl::string_view::npos);
}

}  // namespace
}  // namespace ngf::field
