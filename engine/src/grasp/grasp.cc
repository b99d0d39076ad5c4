#include "ngf/grasp/grasp.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "ngf/io/npy.h"

namespace ngf::grasp {
namespace {

// Strict weak order "a before b": higher score first, NaN scores last.
bool ScoreBefore(double a, double b) {
  if (std::isnan(a)) return false;
  if (std::isnan(b)) return true;
  return a > b;
}

}  // namespace

GraspRow Grasp::ToRow() const {
  GraspRow row;
  row[kColScore] = score;
  row[kColWidth] = width;
  row[kColHeight] = height;
  row[kColDepth] = depth;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) row[kColRotation + 3 * r + c] = R(r, c);
  }
  for (int i = 0; i < 3; ++i) row[kColTranslation + i] = t[i];
  row[kColObjectId] = static_cast<double>(object_id);
  return row;
}

Grasp Grasp::FromRow(absl::Span<const double> row) {
  Grasp g;
  if (row.size() != kGraspRowLen) return g;
  g.score = row[kColScore];
  g.width = row[kColWidth];
  g.height = row[kColHeight];
  g.depth = row[kColDepth];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) g.R(r, c) = row[kColRotation + 3 * r + c];
  }
  for (int i = 0; i < 3; ++i) g.t[i] = row[kColTranslation + i];
  const double id = row[kColObjectId];
  const double rounded = std::nearbyint(id);
  if (std::isfinite(id) && rounded >= std::numeric_limits<int>::min() &&
      rounded <= std::numeric_limits<int>::max()) {
    g.object_id = static_cast<int>(rounded);
  } else {
    g.object_id = -1;
  }
  return g;
}

Grasp Grasp::Transformed(const SE3& T_B_F) const {
  Grasp g = *this;
  g.R = T_B_F.R() * R;
  g.t = T_B_F * t;
  return g;
}

std::string GraspColumnName(size_t col) {
  if (col == kColScore) return "score";
  if (col == kColWidth) return "width";
  if (col == kColHeight) return "height";
  if (col == kColDepth) return "depth";
  if (col >= kColRotation && col < kColRotation + 9) {
    const size_t k = col - kColRotation;
    return absl::StrCat("R(", k / 3, ",", k % 3, ")");
  }
  if (col >= kColTranslation && col < kColTranslation + 3) {
    return absl::StrCat("t[", col - kColTranslation, "]");
  }
  if (col == kColObjectId) return "object_id";
  return absl::StrCat("column ", col);
}

namespace {

// Appends the problems of row `r` (17 values at `v`) to `issues`; returns true
// once `issues` holds `max_issues` entries.
bool AppendRowIssues(const double* v, size_t r, size_t max_issues,
                     std::vector<GraspIssue>* issues) {
  auto add = [&](std::string field, std::string message) {
    issues->push_back({r, std::move(field), std::move(message)});
    return issues->size() >= max_issues;
  };
  for (size_t c = 0; c < kGraspRowLen; ++c) {
    if (!std::isfinite(v[c])) {
      const std::string name = GraspColumnName(c);
      if (add(name, absl::StrCat("grasp row ", r, " field ", name, " (column ", c,
                                 ") is not finite: ", v[c]))) {
        return true;
      }
    }
  }
  if (std::isfinite(v[kColWidth]) && v[kColWidth] < 0) {
    if (add("width", absl::StrCat("grasp row ", r,
                                  " field width (column 1) is negative: ", v[kColWidth], " m"))) {
      return true;
    }
  }
  // Plausible sizes: a gripper is not kilometres wide, nor of negative depth, nor without
  // height (its finger boxes would have no volume for the collision test).
  for (const auto& [col, name, positive] :
       {std::tuple{kColWidth, "width", false}, std::tuple{kColHeight, "height", true},
        std::tuple{kColDepth, "depth", false}}) {
    const double x = v[col];
    if (!std::isfinite(x) || (col == kColWidth && x < 0)) continue;  // reported above
    if (x < 0 || (positive && x == 0) || x > kMaxPlausibleGraspSizeM) {
      if (add(name, absl::StrCat("grasp row ", r, " field ", name, " (column ", col, ") is ", x,
                                 " m, outside ", positive ? "(" : "[", 0, ", ",
                                 kMaxPlausibleGraspSizeM, "] m"))) {
        return true;
      }
    }
  }
  for (int i = 0; i < 3; ++i) {
    const double x = v[kColTranslation + i];
    if (std::isfinite(x) && std::abs(x) > kMaxGraspTranslationM) {
      if (add("t", absl::StrCat("grasp row ", r, " field t (column ", kColTranslation + i, ") is ",
                                x, " m, beyond +-", kMaxGraspTranslationM, " m"))) {
        return true;
      }
    }
  }
  if (const double id = v[kColObjectId];
      std::isfinite(id) && !(id == std::floor(id) && id >= -1 && id <= kMaxGraspObjectId)) {
    if (add("object_id",
            absl::StrCat("grasp row ", r, " field object_id (column ", kColObjectId, ") is ", id,
                         ", expected an integer in [-1, ", kMaxGraspObjectId, "]"))) {
      return true;
    }
  }
  Mat3d R;
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(v[kColRotation + i])) return false;  // already reported
    R(i / 3, i % 3) = v[kColRotation + i];
  }
  const double ortho_err = (R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho_err > kRotationOrthoTol) {
    return add("R", absl::StrCat("grasp row ", r,
                                 " field R (columns 4-12) is not orthonormal: max |R^T R - I| = ",
                                 ortho_err, " > ", kRotationOrthoTol));
  }
  const double det = R.determinant();
  if (det < 0) {
    return add("R", absl::StrCat("grasp row ", r, " field R (columns 4-12) has determinant ", det,
                                 " < 0 (a reflection, not a rotation)"));
  }
  return false;
}

absl::Status IssuesToStatus(const std::vector<GraspIssue>& issues, size_t max_issues) {
  if (issues.empty()) return absl::OkStatus();
  if (issues.size() == 1) return InvalidArgument(issues.front().message);
  size_t bad_rows = 0;
  for (size_t i = 0; i < issues.size(); ++i) {
    if (i == 0 || issues[i].row != issues[i - 1].row) ++bad_rows;
  }
  return InvalidArgument(issues.front().message, " (", issues.size(),
                         issues.size() >= max_issues ? "+" : "", " problems in ", bad_rows,
                         " rows)");
}

constexpr size_t kMaxReportedIssues = 1000;

}  // namespace

std::vector<GraspIssue> FindGraspIssues(absl::Span<const double> data, size_t max_issues) {
  std::vector<GraspIssue> issues;
  if (max_issues == 0) return issues;
  if (data.size() % kGraspRowLen != 0) {
    issues.push_back({0, "shape",
                      absl::StrCat("grasp array has ", data.size(),
                                   " values, not a multiple of the row length ", kGraspRowLen)});
    return issues;
  }
  const size_t num_rows = data.size() / kGraspRowLen;
  for (size_t r = 0; r < num_rows; ++r) {
    if (AppendRowIssues(data.data() + r * kGraspRowLen, r, max_issues, &issues)) break;
  }
  return issues;
}

absl::Status ValidateGraspArray(absl::Span<const double> data) {
  return IssuesToStatus(FindGraspIssues(data, kMaxReportedIssues), kMaxReportedIssues);
}

absl::Status ValidateGrasp(const Grasp& grasp, size_t row_index) {
  const GraspRow row = grasp.ToRow();
  std::vector<GraspIssue> issues;
  AppendRowIssues(row.data(), row_index, kMaxReportedIssues, &issues);
  return IssuesToStatus(issues, kMaxReportedIssues);
}

absl::StatusOr<GraspGroup> GraspGroup::FromArray(absl::Span<const double> data, size_t num_rows) {
  if (data.size() != num_rows * kGraspRowLen) {
    return InvalidArgument("grasp array has ", data.size(), " values, expected ", num_rows,
                           " rows x ", kGraspRowLen, " = ", num_rows * kGraspRowLen);
  }
  NGF_RETURN_IF_ERROR(ValidateGraspArray(data));
  std::vector<Grasp> grasps;
  grasps.reserve(num_rows);
  for (size_t r = 0; r < num_rows; ++r) {
    grasps.push_back(Grasp::FromRow(data.subspan(r * kGraspRowLen, kGraspRowLen)));
  }
  return GraspGroup(std::move(grasps));
}

std::vector<double> GraspGroup::ToArray() const {
  std::vector<double> out;
  out.reserve(grasps_.size() * kGraspRowLen);
  for (const Grasp& g : grasps_) {
    const GraspRow row = g.ToRow();
    out.insert(out.end(), row.begin(), row.end());
  }
  return out;
}

void GraspGroup::Append(const GraspGroup& other) {
  grasps_.insert(grasps_.end(), other.grasps_.begin(), other.grasps_.end());
}

std::vector<size_t> GraspGroup::ScoreOrder() const {
  std::vector<size_t> order(grasps_.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [this](size_t a, size_t b) {
    return ScoreBefore(grasps_[a].score, grasps_[b].score);
  });
  return order;
}

void GraspGroup::SortByScore() {
  std::stable_sort(grasps_.begin(), grasps_.end(),
                   [](const Grasp& a, const Grasp& b) { return ScoreBefore(a.score, b.score); });
}

GraspGroup GraspGroup::Subset(absl::Span<const size_t> indices) const {
  std::vector<Grasp> out;
  out.reserve(indices.size());
  for (size_t i : indices) out.push_back(grasps_[i]);
  return GraspGroup(std::move(out));
}

GraspGroup GraspGroup::Head(size_t n) const {
  n = std::min(n, grasps_.size());
  return GraspGroup(std::vector<Grasp>(grasps_.begin(), grasps_.begin() + n));
}

void GraspGroup::Transform(const SE3& T_B_F) {
  for (Grasp& g : grasps_) g = g.Transformed(T_B_F);
}

GraspGroup GraspGroup::Transformed(const SE3& T_B_F) const {
  GraspGroup out = *this;
  out.Transform(T_B_F);
  return out;
}

void GraspGroup::ClipWidths(double lo, double hi) {
  for (Grasp& g : grasps_) g.width = std::clamp(g.width, lo, hi);
}

bool RepairGraspRowLenient(GraspRow* row, LenientRepairs* repairs) {
  for (double v : *row) {
    if (!std::isfinite(v)) {
      ++repairs->skipped_non_finite;
      return false;
    }
  }
  GraspRow& r = *row;
  if (r[kColWidth] < 0) {
    r[kColWidth] = 0;
    ++repairs->widths_clipped;
  }
  Mat3d R;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) R(a, b) = r[kColRotation + 3 * a + b];
  }
  if (R.determinant() < 0) {
    const Vec3d z = R.col(0).cross(R.col(1));
    for (int a = 0; a < 3; ++a) r[kColRotation + 3 * a + 2] = z[a];
    ++repairs->rotations_unreflected;
  }
  return true;
}

absl::StatusOr<GraspGroup> ReadGraspNpy(const std::string& path, GraspReadMode mode,
                                        LenientRepairs* repairs) {
  LenientRepairs local;
  LenientRepairs* counts = repairs != nullptr ? repairs : &local;
  NGF_ASSIGN_OR_RETURN(const std::string file, io::ReadFile(path));
  NGF_ASSIGN_OR_RETURN(const io::NpyHeader array, io::ParseNpyHeader(file, path));
  if (array.dtype != io::NpyDtype::kFloat64 && array.dtype != io::NpyDtype::kFloat32) {
    return InvalidArgument("grasp file ", path, ": dtype is ", io::NpyDtypeName(array.dtype),
                           ", expected float64 or float32");
  }
  NGF_RETURN_IF_ERROR(
      io::ExpectNpyShape(array.shape, {-1, static_cast<int64_t>(kGraspRowLen)}, path));
  // Row by row from the file's bytes: the only copy is the grasps themselves.
  const char* elements = file.data() + array.data_offset;
  const size_t num_rows = array.shape[0];
  const bool f32 = array.dtype == io::NpyDtype::kFloat32;
  std::vector<Grasp> grasps;
  grasps.reserve(num_rows);
  std::vector<GraspIssue> issues;
  GraspRow row;
  for (size_t r = 0; r < num_rows; ++r) {
    for (size_t c = 0; c < kGraspRowLen; ++c) {
      const size_t i = r * kGraspRowLen + c;
      if (f32) {
        float x;
        std::memcpy(&x, elements + i * sizeof(float), sizeof(float));
        row[c] = x;
      } else {
        std::memcpy(&row[c], elements + i * sizeof(double), sizeof(double));
      }
    }
    if (mode == GraspReadMode::kLenient && !RepairGraspRowLenient(&row, counts)) continue;
    if (AppendRowIssues(row.data(), r, kMaxReportedIssues, &issues)) break;
    if (issues.empty()) grasps.push_back(Grasp::FromRow(row));
  }
  if (!issues.empty()) {
    return Annotate(IssuesToStatus(issues, kMaxReportedIssues), absl::StrCat("grasp file ", path));
  }
  return GraspGroup(std::move(grasps));
}

absl::Status WriteGraspNpy(const std::string& path, const GraspGroup& grasps) {
  const std::vector<double> values = grasps.ToArray();
  return io::WriteNpy(path, absl::Span<const double>(values), {grasps.size(), kGraspRowLen});
}

}  // namespace ngf::grasp
