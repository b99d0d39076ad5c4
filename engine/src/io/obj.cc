#include "ngf/io/obj.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <system_error>
#include <vector>

#include "absl/strings/str_cat.h"
#include "file_util.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"

namespace ngf::io {
namespace {

using internal::Av;

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The whitespace-separated fields of one line.
std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t p = 0;
  while (p < line.size()) {
    while (p < line.size() && IsBlank(line[p])) ++p;
    const size_t b = p;
    while (p < line.size() && !IsBlank(line[p])) ++p;
    if (p > b) out.push_back(line.substr(b, p - b));
  }
  return out;
}

std::string Quote(std::string_view s) {
  return absl::StrCat("'", Av(s.size() > 32 ? s.substr(0, 32) : s), s.size() > 32 ? "...'" : "'");
}

absl::Status ParseVertex(const std::vector<std::string_view>& f, const std::string& where,
                         Vec3f* v) {
  if (f.size() < 4) return InvalidArgument(where, ": a vertex needs x y z");
  for (int a = 0; a < 3; ++a) {
    std::string_view t = f[1 + a];
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    float x = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
    if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) {
      return InvalidArgument(where, ": vertex coordinate ", a,
                             " is not a number: ", Quote(f[1 + a]));
    }
    if (!(std::fabs(x) <= kMaxObjCoordinate)) {
      return InvalidArgument(where, ": vertex coordinate ", a, " = ", Quote(f[1 + a]),
                             " is not finite or beyond ±", kMaxObjCoordinate);
    }
    (*v)[a] = x;
  }
  return absl::OkStatus();
}

// The 0-based vertex index of one face entry ("i", "i/t", "i//n", "i/t/n").
absl::Status ParseFaceIndex(std::string_view entry, size_t num_vertices, const std::string& where,
                            uint32_t* index) {
  const std::string_view head = entry.substr(0, entry.find('/'));
  int64_t i = 0;
  const auto r = std::from_chars(head.data(), head.data() + head.size(), i);
  if (head.empty() || r.ec != std::errc() || r.ptr != head.data() + head.size() || i == 0) {
    return InvalidArgument(where, ": face entry ", Quote(entry), " is not a vertex index");
  }
  const int64_t n = static_cast<int64_t>(num_vertices);
  const int64_t zero_based = i > 0 ? i - 1 : n + i;
  if (zero_based < 0 || zero_based >= n) {
    return InvalidArgument(where, ": face index ", i, " is outside the ", n,
                           " vertices defined so far");
  }
  *index = static_cast<uint32_t>(zero_based);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TriangleMesh> ParseObj(std::string_view text, const std::string& name) {
  TriangleMesh mesh;
  size_t line_no = 0;
  size_t pos = 0;
  std::vector<uint32_t> polygon;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const std::vector<std::string_view> f = SplitFields(line);
    if (f.empty()) continue;
    const std::string where = absl::StrCat(name, ":", line_no);
    if (f[0] == "v") {
      Vec3f v;
      NGF_RETURN_IF_ERROR(ParseVertex(f, where, &v));
      if (mesh.vertices.size() >= UINT32_MAX) return InvalidArgument(where, ": too many vertices");
      mesh.vertices.push_back(v);
    } else if (f[0] == "f") {
      polygon.clear();
      for (size_t k = 1; k < f.size(); ++k) {
        uint32_t index = 0;
        NGF_RETURN_IF_ERROR(ParseFaceIndex(f[k], mesh.vertices.size(), where, &index));
        polygon.push_back(index);
      }
      for (size_t k = 2; k < polygon.size(); ++k) {
        mesh.faces.push_back({polygon[0], polygon[k - 1], polygon[k]});
      }
    }
  }
  return mesh;
}

absl::StatusOr<TriangleMesh> ReadObj(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string text, ReadFile(path));
  return ParseObj(text, path);
}

absl::Status WriteObj(const std::string& path, const TriangleMesh& mesh) {
  const absl::Status valid = mesh.Validate();
  if (!valid.ok()) return Annotate(valid, path);
  std::string out;
  out.reserve(mesh.vertices.size() * 40 + mesh.faces.size() * 24 + 64);
  out += "# ngf mesh: positions and triangles\n";
  char buf[32];
  for (const Vec3f& v : mesh.vertices) {
    out += 'v';
    for (int a = 0; a < 3; ++a) {
      out += ' ';
      const auto r = std::to_chars(buf, buf + sizeof(buf), v[a], std::chars_format::general, 9);
      out.append(buf, r.ptr);
    }
    out += '\n';
  }
  for (const Triangle& t : mesh.faces)
    absl::StrAppend(&out, "f ", t[0] + 1, " ", t[1] + 1, " ", t[2] + 1, "\n");
  return WriteFileAtomic(path, out);
}

}  // namespace ngf::io
