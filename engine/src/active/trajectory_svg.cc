// TrajectorySvg: camera paths seen from above.
#include "ngf/active/trajectory_svg.h"

#include <algorithm>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace ngf::active {
namespace {

constexpr const char* kColors[] = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e",
                                   "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') {
      out += "&lt;";
    } else if (c == '>') {
      out += "&gt;";
    } else if (c == '&') {
      out += "&amp;";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

std::string TrajectorySvg(const std::vector<Vec3d>& all_centers_W,
                          const std::vector<Trajectory>& trajectories, const std::string& title) {
  constexpr double kSize = 520, kMargin = 40, kLegend = 18;
  double lo_x = std::numeric_limits<double>::max(), hi_x = std::numeric_limits<double>::lowest();
  double lo_y = lo_x, hi_y = hi_x;
  auto extend = [&](const Vec3d& p) {
    lo_x = std::min(lo_x, p.x()), hi_x = std::max(hi_x, p.x());
    lo_y = std::min(lo_y, p.y()), hi_y = std::max(hi_y, p.y());
  };
  for (const Vec3d& p : all_centers_W) extend(p);
  for (const Trajectory& t : trajectories) {
    for (const Vec3d& p : t.centers_W) extend(p);
  }
  if (lo_x > hi_x) lo_x = lo_y = -0.5, hi_x = hi_y = 0.5;
  const double span = std::max({hi_x - lo_x, hi_y - lo_y, 1e-3});
  const double scale = (kSize - 2 * kMargin) / span;
  const double cx = 0.5 * (lo_x + hi_x), cy = 0.5 * (lo_y + hi_y);
  auto px = [&](const Vec3d& p) { return kSize / 2 + (p.x() - cx) * scale; };
  auto py = [&](const Vec3d& p) { return kSize / 2 - (p.y() - cy) * scale; };
  const double height = kSize + kLegend * trajectories.size() + 10;
  std::string svg = absl::StrFormat(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" viewBox=\"0 0 "
      "%.0f %.0f\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%%\" "
      "height=\"100%%\" fill=\"white\"/>\n<text x=\"%.0f\" y=\"20\" text-anchor=\"middle\" "
      "font-size=\"14\">%s</text>\n",
      kSize, height, kSize, height, kSize / 2, Escape(title));
  for (const Vec3d& p : all_centers_W) {
    absl::StrAppendFormat(&svg, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"2\" fill=\"#bbbbbb\"/>\n",
                          px(p), py(p));
  }
  for (size_t k = 0; k < trajectories.size(); ++k) {
    const Trajectory& t = trajectories[k];
    const char* color = kColors[k % (sizeof(kColors) / sizeof(kColors[0]))];
    std::string points;
    for (const Vec3d& p : t.centers_W) absl::StrAppendFormat(&points, "%.1f,%.1f ", px(p), py(p));
    absl::StrAppendFormat(&svg,
                          "<polyline points=\"%s\" fill=\"none\" stroke=\"%s\" "
                          "stroke-width=\"2\" stroke-opacity=\"0.85\"/>\n",
                          points, color);
    for (size_t i = 0; i < t.centers_W.size(); ++i) {
      const Vec3d& p = t.centers_W[i];
      if (i == 0) {
        absl::StrAppendFormat(&svg,
                              "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"7\" fill=\"none\" "
                              "stroke=\"%s\" stroke-width=\"2\"/>\n",
                              px(p), py(p), color);
      } else {
        absl::StrAppendFormat(&svg,
                              "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"%s\"/>\n<text "
                              "x=\"%.1f\" y=\"%.1f\" font-size=\"9\" fill=\"%s\">%d</text>\n",
                              px(p), py(p), color, px(p) + 5, py(p) - 5, color, i);
      }
    }
    const double ly = kSize + kLegend * (k + 0.5);
    absl::StrAppendFormat(&svg,
                          "<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"%s\" "
                          "stroke-width=\"3\"/>\n<text x=\"%.0f\" y=\"%.1f\">%s</text>\n",
                          kMargin, ly, kMargin + 24, ly, color, kMargin + 30, ly + 4,
                          Escape(t.label));
  }
  absl::StrAppend(&svg, "</svg>\n");
  return svg;
}

}  // namespace ngf::active
