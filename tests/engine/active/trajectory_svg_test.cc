#include "ngf/active/trajectory_svg.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ngf::active {
namespace {

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(TrajectorySvgTest, DrawsEveryCentreAndOnePathPerTrajectory) {
  const std::vector<Vec3d> all = {{-0.3, 0, 0.4}, {0.3, 0, 0.4}, {0, 0.3, 0.4}, {0, -0.3, 0.4}};
  const std::vector<Trajectory> paths = {
      {.label = "ours <a&b>", .centers_W = {all[0], all[2], all[1]}},
      {.label = "random", .centers_W = {all[0], all[3]}}};
  const std::string svg = TrajectorySvg(all, paths, "scene 100");
  EXPECT_THAT(svg, ::testing::StartsWith("<svg"));
  EXPECT_THAT(svg, ::testing::EndsWith("</svg>\n"));
  EXPECT_EQ(Count(svg, "<polyline"), 2u);
  // 4 grey centres + 5 path points.
  EXPECT_EQ(Count(svg, "<circle"), 9u);
  EXPECT_THAT(svg, ::testing::HasSubstr("ours &lt;a&amp;b&gt;"));
  // The extreme centres land inside the drawing.
  EXPECT_THAT(svg, ::testing::Not(::testing::HasSubstr("cx=\"-")));
}

}  // namespace
}  // namespace ngf::active
