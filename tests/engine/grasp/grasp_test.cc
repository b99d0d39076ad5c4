#include "ngf/grasp/grasp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/grasp/approach_views.h"
#include "ngf/io/npy.h"
#include "testing/test_paths.h"

namespace ngf::grasp {
namespace {

Mat3d RandomRotation(Rng& rng) {
  Quatd q(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
  return q.normalized().toRotationMatrix();
}

Grasp RandomGrasp(Rng& rng) {
  Grasp g;
  g.score = rng.Uniform(0.0, 1.1);
  g.width = rng.Uniform(0.0, 0.12);
  g.height = 0.02;
  g.depth = 0.01 * (1 + rng.UniformInt(4));
  g.R = RandomRotation(rng);
  g.t = Vec3d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5), rng.Uniform(0.2, 0.8));
  g.object_id = static_cast<int>(rng.UniformInt(88)) - 1;
  return g;
}

std::vector<double> RandomArray(size_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    const GraspRow row = RandomGrasp(rng).ToRow();
    out.insert(out.end(), row.begin(), row.end());
  }
  return out;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(GraspTest, RowLayoutMatchesGraspNet) {
  Grasp g;
  g.score = 0.9;
  g.width = 0.05;
  g.height = 0.02;
  g.depth = 0.03;
  g.R << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // rotation about z by +90°
  g.t = Vec3d(0.1, 0.2, 0.3);
  g.object_id = 7;
  const GraspRow row = g.ToRow();
  const GraspRow expected = {0.9, 0.05, 0.02, 0.03, 0, -1, 0, 1, 0, 0, 0, 0, 1, 0.1, 0.2, 0.3, 7};
  EXPECT_EQ(row, expected);
  EXPECT_EQ(Grasp::FromRow(row), g);
}

TEST(GraspTest, RowRoundTripRandom) {
  Rng rng(11);
  for (int i = 0; i < 100; ++i) {
    const Grasp g = RandomGrasp(rng);
    const GraspRow row = g.ToRow();
    EXPECT_EQ(Grasp::FromRow(row), g);
    EXPECT_EQ(Grasp::FromRow(row).ToRow(), row);
  }
}

TEST(GraspTest, FromRowHandlesOddObjectIds) {
  GraspRow row = Grasp().ToRow();
  row[kColObjectId] = 3.0000001;
  EXPECT_EQ(Grasp::FromRow(row).object_id, 3);
  row[kColObjectId] = std::nan("");
  EXPECT_EQ(Grasp::FromRow(row).object_id, -1);
  row[kColObjectId] = 1e20;
  EXPECT_EQ(Grasp::FromRow(row).object_id, -1);
}

TEST(GraspTest, Accessors) {
  Grasp g;
  g.R = Eigen::AngleAxisd(0.3, Vec3d(1, 2, 3).normalized()).toRotationMatrix();
  g.t = Vec3d(0.1, -0.2, 0.4);
  g.depth = 0.02;
  EXPECT_EQ(g.approach(), Vec3d(g.R.col(0)));
  EXPECT_EQ(g.closing(), Vec3d(g.R.col(1)));
  EXPECT_EQ(g.height_axis(), Vec3d(g.R.col(2)));
  EXPECT_LT((g.fingertip_center() - (g.t + 0.02 * g.R.col(0))).norm(), 1e-15);
  EXPECT_LT((g.pose() * Vec3d(0.02, 0, 0) - g.fingertip_center()).norm(), 1e-15);
}

TEST(GraspTest, TransformMapsFramesConsistently) {
  Rng rng(5);
  const Grasp g = RandomGrasp(rng);
  const SE3 T_B_F(RandomRotation(rng), Vec3d(0.3, -0.1, 0.7));
  const Grasp gb = g.Transformed(T_B_F);
  EXPECT_LT((gb.R - T_B_F.R() * g.R).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((gb.t - T_B_F * g.t).norm(), 1e-15);
  EXPECT_LT((gb.fingertip_center() - T_B_F * g.fingertip_center()).norm(), 1e-12);
  EXPECT_EQ(gb.width, g.width);
  EXPECT_EQ(gb.score, g.score);

  GraspGroup group({g, RandomGrasp(rng)});
  GraspGroup back = group.Transformed(T_B_F).Transformed(T_B_F.inverse());
  for (size_t i = 0; i < group.size(); ++i) {
    EXPECT_LT((back[i].R - group[i].R).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((back[i].t - group[i].t).norm(), 1e-12);
  }
}

TEST(GraspGroupTest, ArrayRoundTrip) {
  const std::vector<double> data = RandomArray(25, 3);
  auto group = GraspGroup::FromArray(data, 25);
  ASSERT_TRUE(group.ok()) << group.status();
  ASSERT_EQ(group->size(), 25u);
  EXPECT_EQ(group->ToArray(), data);
  EXPECT_EQ((*group)[4].t.x(), data[4 * 17 + 13]);
  EXPECT_EQ((*group)[4].R(1, 2), data[4 * 17 + 4 + 5]);

  auto empty = GraspGroup::FromArray({}, 0);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
  EXPECT_TRUE(empty->ToArray().empty());

  EXPECT_FALSE(GraspGroup::FromArray(data, 24).ok());
}

TEST(GraspGroupTest, SortByScoreIsStableAndDescending) {
  GraspGroup group;
  const double scores[] = {0.2, 0.9, 0.5, 0.9, std::nan(""), 0.5, 1.0};
  for (int i = 0; i < 7; ++i) {
    Grasp g;
    g.score = scores[i];
    g.object_id = i;
    group.Add(g);
  }
  const std::vector<size_t> order = group.ScoreOrder();
  EXPECT_EQ(order, (std::vector<size_t>{6, 1, 3, 2, 5, 0, 4}));
  group.SortByScore();
  std::vector<int> ids;
  for (const Grasp& g : group) ids.push_back(g.object_id);
  EXPECT_EQ(ids, (std::vector<int>{6, 1, 3, 2, 5, 0, 4}));
  EXPECT_EQ(group.Head(2).size(), 2u);
  EXPECT_EQ(group.Head(100).size(), 7u);
}

TEST(GraspGroupTest, ClipWidths) {
  GraspGroup group;
  for (double w : {-0.01, 0.05, 0.15}) {
    Grasp g;
    g.width = w;
    group.Add(g);
  }
  group.ClipWidths(0.0, kMaxGraspWidthM);
  EXPECT_EQ(group[0].width, 0.0);
  EXPECT_EQ(group[1].width, 0.05);
  EXPECT_EQ(group[2].width, 0.1);
}

TEST(GraspValidationTest, AcceptsGoodRowsWideWidthsAndEmpty) {
  std::vector<double> data = RandomArray(10, 4);
  data[3 * 17 + kColWidth] = 0.25;  // wider than the gripper: accepted (clipped by eval)
  EXPECT_TRUE(ValidateGraspArray(data).ok());
  EXPECT_TRUE(FindGraspIssues(data).empty());
  EXPECT_TRUE(ValidateGraspArray({}).ok());
}

TEST(GraspValidationTest, NaNNamesRowAndField) {
  std::vector<double> data = RandomArray(5, 6);
  data[2 * 17 + kColTranslation + 1] = std::nan("");
  const absl::Status st = ValidateGraspArray(data);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("row 2"), std::string::npos) << st;
  EXPECT_NE(st.message().find("t[1]"), std::string::npos) << st;
  auto group = GraspGroup::FromArray(data, 5);
  ASSERT_FALSE(group.ok());
  EXPECT_NE(group.status().message().find("row 2"), std::string::npos);

  std::vector<GraspIssue> issues = FindGraspIssues(data);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].row, 2u);
  EXPECT_EQ(issues[0].field, "t[1]");

  data[4 * 17 + kColScore] = std::numeric_limits<double>::infinity();
  issues = FindGraspIssues(data);
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[1].row, 4u);
  EXPECT_EQ(issues[1].field, "score");
  EXPECT_NE(ValidateGraspArray(data).message().find("2 problems in 2 rows"), std::string::npos);
}

TEST(GraspValidationTest, NonOrthonormalAndReflectionNameRow) {
  std::vector<double> data = RandomArray(4, 7);
  data[1 * 17 + kColRotation + 0] *= 1.01;  // scaled entry
  const absl::Status st = ValidateGraspArray(data);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("row 1"), std::string::npos) << st;
  EXPECT_NE(st.message().find("field R"), std::string::npos) << st;
  EXPECT_NE(st.message().find("orthonormal"), std::string::npos) << st;

  data = RandomArray(4, 7);
  for (int c = 0; c < 3; ++c) data[3 * 17 + kColRotation + 3 * 2 + c] *= -1;  // flip row 2 of R
  const absl::Status refl = ValidateGraspArray(data);
  ASSERT_FALSE(refl.ok());
  EXPECT_NE(refl.message().find("row 3"), std::string::npos) << refl;
  EXPECT_NE(refl.message().find("determinant"), std::string::npos) << refl;

  // Within tolerance: float32-rounded rotations pass.
  data = RandomArray(4, 7);
  for (double& v : data) v = static_cast<float>(v);
  EXPECT_TRUE(ValidateGraspArray(data).ok());
}

TEST(GraspValidationTest, NegativeWidthRejected) {
  std::vector<double> data = RandomArray(3, 8);
  data[0 * 17 + kColWidth] = -0.001;
  const absl::Status st = ValidateGraspArray(data);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("row 0"), std::string::npos) << st;
  EXPECT_NE(st.message().find("width"), std::string::npos) << st;

  Grasp g;
  g.width = -1;
  const absl::Status single = ValidateGrasp(g, 42);
  ASSERT_FALSE(single.ok());
  EXPECT_NE(single.message().find("row 42"), std::string::npos) << single;
  EXPECT_TRUE(ValidateGrasp(Grasp()).ok());
}

// Negative or 1e30 heights and depths, far translations and fractional object ids used to be
// accepted; each is refused with the row, the field and the value.
TEST(GraspValidationTest, AbsurdSizesTranslationsAndIdsRejected) {
  const std::vector<double> good = RandomArray(4, 9);
  ASSERT_TRUE(ValidateGraspArray(good).ok());
  const auto error_for = [&](size_t column, double value) {
    std::vector<double> data = good;
    data[2 * 17 + column] = value;
    const absl::Status st = ValidateGraspArray(data);
    return st.ok() ? std::string("OK") : std::string(st.message());
  };
  EXPECT_EQ(error_for(kColHeight, -0.02).substr(0, 64),
            "grasp row 2 field height (column 2) is -0.02 m, outside (0, 1] m");
  EXPECT_NE(error_for(kColHeight, 1e30).find("field height (column 2) is 1e+30 m"),
            std::string::npos);
  EXPECT_NE(error_for(kColDepth, -0.01).find("row 2 field depth (column 3) is -0.01 m"),
            std::string::npos);
  EXPECT_NE(error_for(kColWidth, 5.0).find("row 2 field width (column 1) is 5 m"),
            std::string::npos);
  EXPECT_EQ(error_for(kColWidth, 0.14), "OK");  // wide but plausible: clipped at evaluation
  EXPECT_NE(error_for(kColTranslation + 1, -1e9).find("row 2 field t (column 14) is -1e+09 m"),
            std::string::npos);
  EXPECT_NE(error_for(kColObjectId, 2.5).find("field object_id (column 16) is 2.5"),
            std::string::npos);
  EXPECT_NE(error_for(kColObjectId, -7).find("expected an integer in [-1, 1e+06]"),
            std::string::npos);
  EXPECT_EQ(error_for(kColObjectId, -1), "OK");
  EXPECT_EQ(error_for(kColDepth, 0), "OK");
  EXPECT_EQ(error_for(kColHeight, 0),
            "grasp row 2 field height (column 2) is 0 m, outside (0, 1] m");
  // Through the file reader too, float32 included.
  const std::string dir = testing::MakeTempDir();
  std::vector<float> f32(good.begin(), good.end());
  f32[1 * 17 + kColDepth] = 1e30f;
  ASSERT_TRUE(io::WriteNpy(dir + "/deep.npy", absl::Span<const float>(f32), {4, 17}).ok());
  auto deep = ReadGraspNpy(dir + "/deep.npy");
  ASSERT_FALSE(deep.ok());
  EXPECT_NE(deep.status().message().find("deep.npy"), std::string::npos) << deep.status();
  EXPECT_NE(deep.status().message().find("row 1 field depth"), std::string::npos) << deep.status();
}

TEST(GraspNpyTest, Float64FileRoundTrip) {
  const std::string path = testing::MakeTempDir() + "/0000.npy";
  const std::vector<double> data = RandomArray(3, 9);
  auto group = GraspGroup::FromArray(data, 3);
  ASSERT_TRUE(group.ok());
  ASSERT_TRUE(WriteGraspNpy(path, *group).ok());

  auto raw = io::ReadNpy(path);
  ASSERT_TRUE(raw.ok()) << raw.status();
  EXPECT_EQ(raw->dtype, io::NpyDtype::kFloat64);
  EXPECT_EQ(raw->shape, (std::vector<size_t>{3, 17}));

  // Byte-level layout np.load expects: magic, v1.0, '<f8' C-order header,
  // 64-byte aligned data of little-endian doubles.
  const std::string bytes = ReadBytes(path);
  ASSERT_GE(bytes.size(), 10u);
  EXPECT_EQ(bytes.substr(0, 6), "\x93NUMPY");
  const size_t header_len =
      static_cast<uint8_t>(bytes[8]) | (static_cast<size_t>(static_cast<uint8_t>(bytes[9])) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);
  const std::string header = bytes.substr(10, header_len);
  EXPECT_NE(header.find("'descr': '<f8'"), std::string::npos) << header;
  EXPECT_NE(header.find("'fortran_order': False"), std::string::npos) << header;
  EXPECT_NE(header.find("'shape': (3, 17)"), std::string::npos) << header;
  ASSERT_EQ(bytes.size(), 10 + header_len + data.size() * 8);
  double v;
  std::memcpy(&v, bytes.data() + 10 + header_len + 8 * (17 + 13), 8);
  EXPECT_EQ(v, data[17 + 13]);

  auto back = ReadGraspNpy(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, *group);
}

TEST(GraspNpyTest, EmptyFileRoundTrip) {
  const std::string path = testing::MakeTempDir() + "/empty.npy";
  ASSERT_TRUE(WriteGraspNpy(path, GraspGroup()).ok());
  auto raw = io::ReadNpy(path);
  ASSERT_TRUE(raw.ok()) << raw.status();
  EXPECT_EQ(raw->shape, (std::vector<size_t>{0, 17}));
  auto back = ReadGraspNpy(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(back->empty());
}

TEST(GraspNpyTest, ReadsHandMadeNumpyFile) {
  // The exact bytes np.save(np.zeros((2,17))...) writes (format 1.0, header
  // padded with spaces to a 64-byte boundary, ending in '\n').
  std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 17), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string bytes = "\x93NUMPY";
  bytes += '\x01';
  bytes += '\x00';
  bytes += static_cast<char>(header.size() & 0xff);
  bytes += static_cast<char>(header.size() >> 8);
  bytes += header;
  const std::vector<double> data = RandomArray(2, 10);
  bytes.append(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(double));
  const std::string path = testing::MakeTempDir() + "/numpy.npy";
  WriteBytes(path, bytes);
  auto back = ReadGraspNpy(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->ToArray(), data);
}

TEST(GraspNpyTest, ReadsFloat32) {
  const std::string path = testing::MakeTempDir() + "/f32.npy";
  const std::vector<double> data = RandomArray(4, 12);
  std::vector<float> f(data.begin(), data.end());
  ASSERT_TRUE(io::WriteNpy(path, absl::Span<const float>(f), {4, 17}).ok());
  auto back = ReadGraspNpy(path);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->size(), 4u);
  const std::vector<double> got = back->ToArray();
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], static_cast<double>(f[i])) << i;
}

TEST(GraspNpyTest, RejectsBadShapeDtypeAndRows) {
  const std::string dir = testing::MakeTempDir();
  const std::vector<double> data = RandomArray(2, 13);
  ASSERT_TRUE(io::WriteNpy(dir + "/flat.npy", absl::Span<const double>(data), {34}).ok());
  auto flat = ReadGraspNpy(dir + "/flat.npy");
  ASSERT_FALSE(flat.ok());
  EXPECT_NE(flat.status().message().find("flat.npy"), std::string::npos) << flat.status();

  ASSERT_TRUE(io::WriteNpy(dir + "/wide.npy", absl::Span<const double>(data), {1, 34}).ok());
  EXPECT_FALSE(ReadGraspNpy(dir + "/wide.npy").ok());

  std::vector<int32_t> ints(34, 0);
  ASSERT_TRUE(io::WriteNpy(dir + "/int.npy", absl::Span<const int32_t>(ints), {2, 17}).ok());
  auto as_int = ReadGraspNpy(dir + "/int.npy");
  ASSERT_FALSE(as_int.ok());
  EXPECT_NE(as_int.status().message().find("int32"), std::string::npos) << as_int.status();

  std::vector<double> bad = data;
  bad[17 + kColWidth] = std::nan("");
  ASSERT_TRUE(io::WriteNpy(dir + "/nan.npy", absl::Span<const double>(bad), {2, 17}).ok());
  auto nan = ReadGraspNpy(dir + "/nan.npy");
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("nan.npy"), std::string::npos) << nan.status();
  EXPECT_NE(nan.status().message().find("row 1 field width"), std::string::npos) << nan.status();

  EXPECT_FALSE(ReadGraspNpy(dir + "/missing.npy").ok());
}

}  // namespace
}  // namespace ngf::grasp

namespace ngf::grasp {
namespace {

// The rows strict reading refuses and lenient reading repairs as graspnetAPI reads them.
TEST(GraspLenientTest, StrictRefusesWhatLenientRepairsOrSkips) {
  GraspGroup g;
  for (int i = 0; i < 5; ++i) {
    Grasp x;
    x.score = 1.0 - 0.1 * i;
    x.width = 0.05;
    x.depth = 0.02;
    x.R = ViewpointToMatrix(Vec3d(0.1 * i, 0.2, -1.0), 0.3 * i);
    x.t = Vec3d(0.01 * i, 0, 0.05);
    g.Add(x);
  }
  std::vector<double> rows = g.ToArray();
  rows[1 * kGraspRowLen + kColTranslation] = std::numeric_limits<double>::quiet_NaN();
  rows[2 * kGraspRowLen + kColWidth] = -0.01;
  for (int a = 0; a < 3; ++a) rows[3 * kGraspRowLen + kColRotation + 3 * a + 2] *= -1;  // reflect
  const std::string dir = ::ngf::testing::MakeTempDir();
  const std::string path = dir + "/bad.npy";
  ASSERT_TRUE(io::WriteNpy(path, absl::Span<const double>(rows), {5, kGraspRowLen}).ok());
  auto strict = ReadGraspNpy(path);
  ASSERT_FALSE(strict.ok());
  EXPECT_NE(strict.status().message().find("row 1"), std::string::npos) << strict.status();
  LenientRepairs repairs;
  auto lenient = ReadGraspNpy(path, GraspReadMode::kLenient, &repairs);
  ASSERT_TRUE(lenient.ok()) << lenient.status();
  EXPECT_EQ(lenient->size(), 4u);  // the NaN row is skipped
  EXPECT_EQ(repairs.skipped_non_finite, 1u);
  EXPECT_EQ(repairs.widths_clipped, 1u);
  EXPECT_EQ(repairs.rotations_unreflected, 1u);
  EXPECT_EQ((*lenient)[1].width, 0.0);                    // row 2, clipped
  EXPECT_NEAR((*lenient)[2].R.determinant(), 1.0, 1e-9);  // row 3: a rotation again
  EXPECT_EQ((*lenient)[2].R.col(0), g[3].R.col(0));       // with the same approach and closing axes
  EXPECT_EQ((*lenient)[2].R.col(1), g[3].R.col(1));
  EXPECT_EQ((*lenient)[3], g[4]);  // untouched rows stay bit-exact
  // Non-orthonormal rotations are refused in both modes.
  rows[4 * kGraspRowLen + kColRotation] = 2.0;
  ASSERT_TRUE(io::WriteNpy(path, absl::Span<const double>(rows), {5, kGraspRowLen}).ok());
  EXPECT_FALSE(ReadGraspNpy(path, GraspReadMode::kLenient).ok());
}

}  // namespace
}  // namespace ngf::grasp
