#include "ngf/grasp/nms.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <list>
#include <string>
#include <vector>

#include "ngf/core/random.h"

namespace ngf::grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Grasp MakeGrasp(double score, const Vec3d& t, const Mat3d& R = Mat3d::Identity()) {
  Grasp g;
  g.score = score;
  g.t = t;
  g.R = R;
  g.width = 0.05;
  g.depth = 0.02;
  return g;
}

Mat3d RotZ(double deg) { return Eigen::AngleAxisd(deg * kDeg, Vec3d::UnitZ()).toRotationMatrix(); }

Mat3d RandomRotation(Rng& rng) {
  return Quatd(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal())
      .normalized()
      .toRotationMatrix();
}

Mat3d Perturb(const Mat3d& R, double sigma_rad, Rng& rng) {
  const Vec3d axis = Vec3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
  return R * Eigen::AngleAxisd(rng.Normal(0, sigma_rad), axis).toRotationMatrix();
}

// Both implementations, checked against each other.
std::vector<size_t> Nms(const GraspGroup& g, const NmsOptions& o = {}) {
  const std::vector<size_t> fast = PoseNmsIndices(g, o);
  const std::vector<size_t> brute = PoseNmsIndicesBruteForce(g, o);
  EXPECT_EQ(fast, brute);
  return fast;
}

TEST(NmsTest, Distances) {
  EXPECT_DOUBLE_EQ(TranslationDistance(Vec3d(0, 0, 0), Vec3d(0.03, 0.04, 0)), 0.05);
  EXPECT_NEAR(RotationDistance(Mat3d::Identity(), RotZ(10)), 10 * kDeg, 1e-12);
  EXPECT_NEAR(RotationDistance(RotZ(170), RotZ(-170)), 20 * kDeg, 1e-9);
  EXPECT_NEAR(RotationDistance(Mat3d::Identity(), RotZ(180)), kPi, 1e-9);
  EXPECT_EQ(RotationDistance(RotZ(33), RotZ(33)), 0.0);  // clamped, no NaN
}

TEST(NmsTest, CloseAndSimilarSuppressed) {
  // 2 cm apart, 10° → the lower score is suppressed.
  GraspGroup g({MakeGrasp(0.5, Vec3d(0.02, 0, 0), RotZ(10)), MakeGrasp(0.9, Vec3d(0, 0, 0))});
  EXPECT_EQ(Nms(g), (std::vector<size_t>{1}));
  const GraspGroup kept = PoseNms(g);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].score, 0.9);
}

TEST(NmsTest, FarApartBothKept) {
  GraspGroup g({MakeGrasp(0.9, Vec3d(0, 0, 0)), MakeGrasp(0.5, Vec3d(0.04, 0, 0), RotZ(10))});
  EXPECT_EQ(Nms(g), (std::vector<size_t>{0, 1}));
  // With a 5 cm translation threshold the second one goes.
  NmsOptions wide;
  wide.translation_thresh_m = 0.05;
  EXPECT_EQ(Nms(g, wide), (std::vector<size_t>{0}));
}

TEST(NmsTest, CloseButRotatedBothKept) {
  GraspGroup g({MakeGrasp(0.9, Vec3d(0, 0, 0)), MakeGrasp(0.5, Vec3d(0.02, 0, 0), RotZ(40))});
  EXPECT_EQ(Nms(g), (std::vector<size_t>{0, 1}));
  NmsOptions loose;
  loose.rotation_thresh_rad = 45 * kDeg;
  EXPECT_EQ(Nms(g, loose), (std::vector<size_t>{0}));
}

TEST(NmsTest, StrictThresholds) {
  // Exactly at the thresholds → not suppressed ("<", as graspnms).
  NmsOptions o;
  o.translation_thresh_m = 0.25;  // exactly representable distances
  o.rotation_thresh_rad = kPi;    // rotation never limits
  GraspGroup g({MakeGrasp(0.9, Vec3d(0, 0, 0)), MakeGrasp(0.5, Vec3d(0.25, 0, 0)),
                MakeGrasp(0.4, Vec3d(0, 0.125, 0))});
  EXPECT_EQ(Nms(g, o), (std::vector<size_t>{0, 1}));
}

TEST(NmsTest, GreedyChainOnlyKeptGraspsSuppress) {
  // A suppresses B (2.5 cm); C is 2.5 cm from B but 5 cm from A, and B is gone,
  // so C survives.
  GraspGroup g({MakeGrasp(0.8, Vec3d(0.05, 0, 0)), MakeGrasp(1.0, Vec3d(0, 0, 0)),
                MakeGrasp(0.9, Vec3d(0.025, 0, 0))});
  EXPECT_EQ(Nms(g), (std::vector<size_t>{1, 0}));
}

TEST(NmsTest, StableOnTiesAndIgnoresObjectIdAndWidth) {
  Grasp a = MakeGrasp(0.7, Vec3d(0, 0, 0));
  Grasp b = a;
  a.object_id = 3;
  b.object_id = 5;
  b.width = 0.09;
  GraspGroup g({a, b});
  EXPECT_EQ(Nms(g), (std::vector<size_t>{0}));
  GraspGroup rev({b, a});
  EXPECT_EQ(Nms(rev), (std::vector<size_t>{0}));
  EXPECT_TRUE(Nms(GraspGroup()).empty());
}

TEST(NmsTest, NonFiniteGraspsNeverInteract) {
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  GraspGroup g({MakeGrasp(0.9, Vec3d(0, 0, 0)), MakeGrasp(0.8, Vec3d(nan, 0, 0)),
                MakeGrasp(0.7, Vec3d(inf, 0, 0)), MakeGrasp(0.6, Vec3d(inf, 0, 0)),
                MakeGrasp(0.5, Vec3d(0.01, 0, 0)), MakeGrasp(nan, Vec3d(0.2, 0, 0))});
  Grasp bad_rot = MakeGrasp(0.4, Vec3d(0.001, 0, 0));
  bad_rot.R(0, 0) = nan;
  g.Add(bad_rot);
  EXPECT_EQ(Nms(g), (std::vector<size_t>{0, 1, 2, 3, 6, 5}));
}

// Independent check of the greedy contract on a result.
void ExpectGreedyContract(const GraspGroup& g, const std::vector<size_t>& kept,
                          const NmsOptions& o) {
  const std::vector<size_t> order = g.ScoreOrder();
  std::vector<int> rank(g.size());
  for (size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<int>(r);
  std::vector<bool> is_kept(g.size(), false);
  for (size_t k = 0; k < kept.size(); ++k) {
    is_kept[kept[k]] = true;
    if (k > 0) {
      EXPECT_LT(rank[kept[k - 1]], rank[kept[k]]);
    }
  }
  auto close = [&](size_t i, size_t j) {
    return TranslationDistance(g[i].t, g[j].t) < o.translation_thresh_m &&
           RotationDistance(g[i].R, g[j].R) < o.rotation_thresh_rad;
  };
  for (size_t a = 0; a < kept.size(); ++a) {
    for (size_t b = a + 1; b < kept.size(); ++b) {
      ASSERT_FALSE(close(kept[a], kept[b])) << kept[a] << " " << kept[b];
    }
  }
  for (size_t j = 0; j < g.size(); ++j) {
    if (is_kept[j]) continue;
    bool has_suppressor = false;
    for (size_t i : kept) has_suppressor = has_suppressor || (rank[i] < rank[j] && close(i, j));
    ASSERT_TRUE(has_suppressor) << j;
  }
}

struct Config {
  std::string name;
  std::function<GraspGroup(Rng&)> make;
};

std::vector<Config> RandomConfigs() {
  constexpr int kN = 2000;
  std::vector<Config> configs;
  configs.push_back({"uniform_1m", [](Rng& rng) {
                       GraspGroup g;
                       for (int i = 0; i < kN; ++i) {
                         g.Add(MakeGrasp(rng.Uniform(),
                                         Vec3d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5),
                                               rng.Uniform(0, 0.3)),
                                         RandomRotation(rng)));
                       }
                       return g;
                     }});
  configs.push_back(
      {"objects_clusters", [](Rng& rng) {
         // 10 "objects" (1 cm spread), a few dominant approach rotations each.
         std::vector<Vec3d> centres;
         std::vector<std::vector<Mat3d>> bases(10);
         for (int c = 0; c < 10; ++c) {
           centres.emplace_back(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3),
                                rng.Uniform(0, 0.1));
           for (int k = 0; k < 3; ++k) bases[c].push_back(RandomRotation(rng));
         }
         GraspGroup g;
         for (int i = 0; i < kN; ++i) {
           const int c = static_cast<int>(rng.UniformInt(10));
           const Mat3d& base = bases[c][rng.UniformInt(3)];
           g.Add(MakeGrasp(
               rng.Uniform(),
               centres[c] + Vec3d(rng.Normal(0, 0.01), rng.Normal(0, 0.01), rng.Normal(0, 0.01)),
               Perturb(base, 20 * kDeg, rng)));
         }
         return g;
       }});
  configs.push_back(
      {"dense_ball", [](Rng& rng) {
         // Everything within a few cm: many rotation-only decisions.
         GraspGroup g;
         for (int i = 0; i < kN; ++i) {
           g.Add(MakeGrasp(rng.Uniform(),
                           Vec3d(rng.Normal(0, 0.01), rng.Normal(0, 0.01), rng.Normal(0, 0.01)),
                           Perturb(Mat3d::Identity(), 40 * kDeg, rng)));
         }
         return g;
       }});
  configs.push_back({"lattice_ties", [](Rng& rng) {
                       // Translations on a lattice of 0.015 m (pairs exactly at 0.03 m and on
                       // cell boundaries), rotations from 4 fixed ones, quantised scores (ties).
                       const Mat3d rots[4] = {Mat3d::Identity(), RotZ(15), RotZ(30), RotZ(90)};
                       GraspGroup g;
                       for (int i = 0; i < kN; ++i) {
                         const Vec3d t(0.015 * static_cast<double>(rng.UniformInt(12)) - 0.09,
                                       0.015 * static_cast<double>(rng.UniformInt(12)) - 0.09,
                                       0.015 * static_cast<double>(rng.UniformInt(4)));
                         g.Add(MakeGrasp(0.1 * static_cast<double>(rng.UniformInt(10)), t,
                                         rots[rng.UniformInt(4)]));
                       }
                       return g;
                     }});
  configs.push_back({"line_with_outliers", [](Rng& rng) {
                       // Grasps along a 1 m line (negative coordinates too), plus a few NaN
                       // translations and NaN scores.
                       GraspGroup g;
                       for (int i = 0; i < kN; ++i) {
                         Vec3d t(rng.Uniform(-1.0, 0.0), 0.001 * rng.Normal(), -0.2);
                         double score = rng.Uniform();
                         if (i % 197 == 0) t.x() = std::nan("");
                         if (i % 211 == 0) score = std::nan("");
                         g.Add(MakeGrasp(score, t, Perturb(RotZ(45), 25 * kDeg, rng)));
                       }
                       return g;
                     }});
  return configs;
}

TEST(NmsTest, FastEqualsBruteForceOnRandomConfigurations) {
  std::vector<NmsOptions> options(4);
  options[1].translation_thresh_m = 0.01;
  options[1].rotation_thresh_rad = 5 * kDeg;
  options[2].translation_thresh_m = 0.1;
  options[2].rotation_thresh_rad = 60 * kDeg;
  options[3].translation_thresh_m = 0.03;
  options[3].rotation_thresh_rad = 4.0;  // > π: translation only
  for (const Config& config : RandomConfigs()) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      Rng rng(DeriveSeed(seed, std::hash<std::string>{}(config.name)));
      const GraspGroup g = config.make(rng);
      ASSERT_EQ(g.size(), 2000u);
      for (size_t k = 0; k < options.size(); ++k) {
        SCOPED_TRACE(config.name + " seed " + std::to_string(seed) + " options " +
                     std::to_string(k));
        const std::vector<size_t> fast = PoseNmsIndices(g, options[k]);
        const std::vector<size_t> brute = PoseNmsIndicesBruteForce(g, options[k]);
        ASSERT_EQ(fast, brute);
        EXPECT_GT(fast.size(), 0u);
        if (k == 0 && seed == 1) {
          ExpectGreedyContract(g, fast, options[k]);
          if (config.name != "uniform_1m") {
            EXPECT_LT(fast.size(), g.size());
          }
        }
      }
    }
  }
}

TEST(NmsTest, DegenerateThresholdsAndHugeCoordinates) {
  Rng rng(77);
  GraspGroup g;
  for (int i = 0; i < 300; ++i) {
    g.Add(MakeGrasp(rng.Uniform(),
                    Vec3d(rng.Normal(0, 0.02), rng.Normal(0, 0.02), rng.Normal(0, 0.02)),
                    Perturb(Mat3d::Identity(), 30 * kDeg, rng)));
  }
  for (double tt :
       {0.0, -1.0, 1e-300, 1e-12, 1e9, std::numeric_limits<double>::infinity(), std::nan("")}) {
    NmsOptions o;
    o.translation_thresh_m = tt;
    SCOPED_TRACE(tt);
    Nms(g, o);
  }
  NmsOptions no_rot;
  no_rot.rotation_thresh_rad = 0.0;
  EXPECT_EQ(Nms(g, no_rot).size(), g.size());
  // Far from the origin (falls back to the reference beyond 1e9 cells).
  GraspGroup far = g.Transformed(SE3::Translation(Vec3d(1e12, -1e12, 5e11)));
  Nms(far);
  GraspGroup mid = g.Transformed(SE3::Translation(Vec3d(1e5, -3e4, 7)));
  Nms(mid);
}

}  // namespace
}  // namespace ngf::grasp

namespace ngf::grasp {
namespace {

// graspnms (grasp_nms.nms_grasp) transcribed: its argsort, then the greedy walk over a linked
// list that erases every later grasp the current one suppresses.
std::vector<size_t> GraspNmsTranscript(const GraspGroup& grasps, const NmsOptions& options) {
  const std::vector<size_t> order = GraspNmsScoreOrder(grasps);
  std::list<size_t> sorted_arg(order.begin(), order.end());
  for (auto current = sorted_arg.begin(); current != sorted_arg.end(); ++current) {
    auto num = std::next(current);
    while (num != sorted_arg.end()) {
      const Grasp& a = grasps[*current];
      const Grasp& b = grasps[*num];
      if (TranslationDistance(a.t, b.t) < options.translation_thresh_m &&
          RotationDistance(a.R, b.R) < options.rotation_thresh_rad) {
        num = sorted_arg.erase(num);
      } else {
        ++num;
      }
    }
  }
  return std::vector<size_t>(sorted_arg.begin(), sorted_arg.end());
}

TEST(NmsTest, GraspNmsTieOrderIsStdSortsAndDiffersFromStable) {
  Rng rng(4);
  GraspGroup grasps;
  for (int i = 0; i < 60; ++i) {
    // Three score levels, many ties; translations on a 2 cm lattice so that neighbours suppress.
    grasps.Add(MakeGrasp(0.25 * (1 + i % 3), Vec3d(0.02 * (i % 8), 0.02 * (i / 8), 0),
                         RotZ(rng.Uniform(-20, 20))));
  }
  const std::vector<size_t> order = GraspNmsScoreOrder(grasps);
  ASSERT_EQ(order.size(), grasps.size());
  for (size_t i = 1; i < order.size(); ++i) {
    EXPECT_GE(grasps[order[i - 1]].score, grasps[order[i]].score);
  }
  EXPECT_NE(order, grasps.ScoreOrder());  // 20 equal scores per level: std::sort reorders ties
  NmsOptions options;
  options.tie_order = TieOrder::kGraspNms;
  EXPECT_EQ(PoseNmsIndices(grasps, options), GraspNmsTranscript(grasps, options));
  EXPECT_EQ(PoseNmsIndicesBruteForce(grasps, options), GraspNmsTranscript(grasps, options));
  EXPECT_NE(PoseNmsIndices(grasps, options), PoseNmsIndices(grasps, NmsOptions()));
}

}  // namespace
}  // namespace ngf::grasp
