#include "ngf/field/field_io.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "field_test_util.h"
#include "ngf/field/seeded_planes.h"
#include "ngf/io/binary_stream.h"

namespace ngf::field {
namespace {

using testing::BitEqual;
using testing::MakeField;
using testing::RandomPoints;
using testing::RandomVector;
using testing::SmallConfig;

// Adam steps on random points of `box` (default: the whole field).
void TrainSteps(NeuralGraspnessField* field, SparseAdam* adam, uint64_t seed, int steps,
                const Bounds3f* box = nullptr) {
  BatchContext ctx(*field, 1);
  FieldGradients g(*field);
  Rng rng(seed);
  for (int s = 0; s < steps; ++s) {
    const std::vector<Vec3f> pts = box != nullptr ? RandomPoints(rng, 500, *box, 0.0)
                                                  : RandomPoints(rng, 500, field->bounds_W());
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

size_t DenseBytes(const NeuralGraspnessField& f) {
  size_t n = 0;
  for (int b = 0; b < kNumBranches; ++b) n += f.planes(b).num_values() * sizeof(float);
  return n;
}

// The version-1 layout (every texel, no run tables), written as field_io.h documents it, for
// the reader's backward compatibility.
std::string VersionOneBlob(const NeuralGraspnessField& f, const SparseAdam& adam) {
  std::stringstream out;
  io::BinaryWriter w(out);
  w.Bytes("NGFFIELD", 8);
  w.Pod<uint32_t>(1);
  const FieldConfig& c = f.config();
  for (float v : {c.bounds_W.min.x(), c.bounds_W.min.y(), c.bounds_W.min.z(), c.bounds_W.max.x(),
                  c.bounds_W.max.y(), c.bounds_W.max.z(), c.bound_dividable_m, c.coarse_res_m,
                  c.fine_res_m, c.color_coarse_res_m, c.color_fine_res_m}) {
    w.Pod(v);
  }
  w.Pod<int32_t>(c.channels);
  w.Pod(c.init_std);
  w.Pod(c.beta_init);
  w.Pod(c.seed);
  for (int b = 0; b < kNumBranches; ++b) {
    for (int p = 0; p < kPlanesPerSet; ++p) {
      w.Pod<int32_t>(f.planes(b).shape(p).width);
      w.Pod<int32_t>(f.planes(b).shape(p).height);
    }
    w.Floats(f.planes(b).data());
  }
  for (int b = 0; b < kNumBranches; ++b) {
    w.Pod<int32_t>(f.decoder(b).out_dim());
    w.Floats(f.decoder(b).params());
  }
  w.Pod(f.beta());
  w.Pod<uint8_t>(1);
  for (float lr : adam.options().lr) w.Pod(lr);
  w.Pod(adam.options().beta1);
  w.Pod(adam.options().beta2);
  w.Pod(adam.options().eps);
  for (int g = 0; g < kNumParamGroups; ++g) w.Pod(adam.step(g));
  for (int b = 0; b < kNumBranches; ++b) {
    w.Floats(adam.state().plane_m(b));
    w.Floats(adam.state().plane_v(b));
    w.Floats(adam.state().decoder_m(b));
    w.Floats(adam.state().decoder_v(b));
  }
  w.Pod(adam.state().beta_m());
  w.Pod(adam.state().beta_v());
  w.Bytes("NGFFEND!", 8);
  return out.str();
}

TEST(FieldIoTest, StoresOnlyTheTexelsThatLeftTheirSeededValues) {
  NeuralGraspnessField a = MakeField(SmallConfig(0.01f, 1));
  SparseAdam adam_a = *SparseAdam::Create(a);
  std::stringstream fresh;
  ASSERT_TRUE(SaveFieldState(a, &adam_a, fresh).ok());
  // An untrained field is its seed: the planes cost their empty run tables only.
  EXPECT_EQ(fresh.str().size(),
            VersionOneBlob(a, adam_a).size() - 3 * DenseBytes(a) + kNumBranches * sizeof(uint32_t));

  // Training in one corner touches a part of the texels: the state holds those (values and
  // moments) and is exact; loading into a field of another seed restores the seeded rest.
  const Bounds3f corner(a.bounds_W().min, a.bounds_W().min + Vec3f(0.1f, 0.1f, 0.05f));
  TrainSteps(&a, &adam_a, 10, 3, &corner);
  std::stringstream trained;
  ASSERT_TRUE(SaveFieldState(a, &adam_a, trained).ok());
  EXPECT_GT(trained.str().size(), fresh.str().size());
  EXPECT_LT(trained.str().size(), 3 * DenseBytes(a) / 2);  // dense with moments: 3x
  NeuralGraspnessField b = MakeField(SmallConfig(0.01f, 99));
  SparseAdam adam_b = *SparseAdam::Create(b);
  TrainSteps(&b, &adam_b, 5, 1);
  ASSERT_TRUE(LoadFieldState(trained, &b, &adam_b).ok());
  ExpectSameState(a, adam_a, b, adam_b);
  TrainSteps(&a, &adam_a, 20, 2);
  TrainSteps(&b, &adam_b, 20, 2);
  ExpectSameState(a, adam_a, b, adam_b);

  // A value changed outside the optimiser (zero moments) is stored too, and so is -0.0 where
  // the seed drew +0.0 or anything else (bit-for-bit comparison).
  NeuralGraspnessField c = MakeField(SmallConfig(0.01f, 1));
  c.planes(kGraspnessBranch).data()[12345] = 0.5f;
  c.planes(kGeometryBranch).data()[7] = -0.0f;
  std::stringstream edited;
  ASSERT_TRUE(SaveFieldState(c, nullptr, edited).ok());
  NeuralGraspnessField d = MakeField(SmallConfig(0.01f, 1));
  ASSERT_TRUE(LoadFieldState(edited, &d, nullptr).ok());
  for (int k = 0; k < kNumBranches; ++k) {
    EXPECT_TRUE(BitEqual(c.planes(k).data(), d.planes(k).data())) << BranchName(k);
  }
}

TEST(FieldIoTest, ReadsVersionOne) {
  NeuralGraspnessField a = MakeField(SmallConfig(0.01f, 1));
  SparseAdam adam_a = *SparseAdam::Create(a);
  TrainSteps(&a, &adam_a, 10, 2);
  std::stringstream v1(VersionOneBlob(a, adam_a));
  NeuralGraspnessField b = MakeField(SmallConfig(0.01f, 3));
  SparseAdam adam_b = *SparseAdam::Create(b);
  ASSERT_TRUE(LoadFieldState(v1, &b, &adam_b).ok());
  ExpectSameState(a, adam_a, b, adam_b);
}

TEST(FieldIoTest, CorruptRunTablesAreDataLossAndLeaveTheFieldUnchanged) {
  NeuralGraspnessField a = MakeField(SmallConfig(0.01f, 1));
  SparseAdam adam_a = *SparseAdam::Create(a);
  const Bounds3f corner(a.bounds_W().min, a.bounds_W().min + Vec3f(0.1f, 0.1f, 0.05f));
  TrainSteps(&a, &adam_a, 10, 1, &corner);
  std::stringstream blob;
  ASSERT_TRUE(SaveFieldState(a, &adam_a, blob).ok());
  const std::string bytes = blob.str();
  // The geometry run table follows the header (76 bytes) and the six plane shapes (48).
  constexpr size_t kRunCount = 76 + 48;
  uint32_t count;
  std::memcpy(&count, &bytes[kRunCount], 4);
  ASSERT_GE(count, 2u);
  auto load = [&](const std::string& data) {
    NeuralGraspnessField f = MakeField(SmallConfig(0.01f, 5));
    const NeuralGraspnessField f0 = f;
    SparseAdam adam = *SparseAdam::Create(f);
    std::stringstream in(data);
    const absl::Status s = LoadFieldState(in, &f, &adam);
    EXPECT_TRUE(BitEqual(f.planes(0).data(), f0.planes(0).data()));
    return s;
  };
  auto with_u32 = [&](size_t at, uint32_t v) {
    std::string bad = bytes;
    std::memcpy(&bad[at], &v, 4);
    return bad;
  };
  absl::Status s = load(with_u32(kRunCount, 0xFFFFFFFFu));
  EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(s.message().find("geometry planes has 4294967295 runs"), absl::string_view::npos) << s;
  s = load(with_u32(kRunCount + 4 + 8, 0));  // the second run starts before the first ends
  EXPECT_NE(s.message().find("out of order"), absl::string_view::npos) << s;
  s = load(with_u32(kRunCount + 8, 0));  // the first run is empty
  EXPECT_NE(s.message().find("is empty"), absl::string_view::npos) << s;
  s = load(with_u32(kRunCount + 8, 0x7FFFFFFFu));  // past the last texel
  EXPECT_NE(s.message().find("outside its"), absl::string_view::npos) << s;
  std::string nan_std = bytes;
  const float nan = std::nanf("");
  std::memcpy(&nan_std[60], &nan, 4);  // init_std seeds the texels left out
  s = load(nan_std);
  EXPECT_NE(s.message().find("init_std nan"), absl::string_view::npos) << s;
}

TEST(SeededPlanesTest, OneCopyPerConfigEqualToAFreshField) {
  const FieldConfig c = SmallConfig(0.02f, 11);
  const NeuralGraspnessField f = MakeField(c);
  for (int b = 0; b < kNumBranches; ++b) {
    const std::shared_ptr<const FeaturePlanes> s = SeededPlanes(c, b);
    EXPECT_EQ(s.get(), SeededPlanes(c, b).get()) << "shared while held";
    EXPECT_TRUE(BitEqual(s->data(), f.planes(b).data())) << BranchName(b);
    const auto other = SeededPlanes(c, b, c.init_std, 12);
    EXPECT_FALSE(BitEqual(other->data(), s->data()));
    // The draws themselves: N(0, init_std²) from DeriveSeed(seed, branch), texel-major.
    Rng rng(DeriveSeed(11, static_cast<uint64_t>(b)));
    EXPECT_EQ(s->data()[0], static_cast<float>(rng.Normal() * 0.02f));
  }
}

}  // namespace
}  // namespace ngf::field
