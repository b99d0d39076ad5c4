// Generates the marching-cubes case table from the cube convention and the
// face rule documented in marching_cubes.h. Nothing here is copied from a
// published table. For each of the 256 corner configurations:
//   1. each cube face gets oriented isoline segments between its crossed
//      edges. An ambiguous face (alternating signs) gets two segments, each
//      cutting off one inside corner. Each segment is oriented with the
//      inside corners on its right, seen from outside the cube;
//   2. the segments are chained head to tail into closed loops;
//   3. each loop is triangulated as a disk, with the least total area (edge
//      midpoints as vertices) among the triangulations that have no diagonal
//      lying in a cube face. Triangles keep the loop's orientation, which
//      makes them counter-clockwise seen from the outside (free space).
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <vector>

#include "ngf/geometry/marching_cubes.h"

namespace ngf::geometry {
namespace {

using P3 = std::array<double, 3>;

P3 Sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P3 Cross(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double Dot(const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

P3 CornerPos(int c) {
  return {double(kMcCornerOffset[c][0]), double(kMcCornerOffset[c][1]),
          double(kMcCornerOffset[c][2])};
}
P3 EdgeMid(int e) {
  const P3 a = CornerPos(kMcEdgeCorners[e][0]);
  const P3 b = CornerPos(kMcEdgeCorners[e][1]);
  return {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
}

int EdgeBetween(int a, int b) {
  for (int e = 0; e < 12; ++e) {
    const int p = kMcEdgeCorners[e][0], q = kMcEdgeCorners[e][1];
    if ((p == a && q == b) || (p == b && q == a)) return e;
  }
  return -1;
}

struct Face {
  std::array<int, 4> corners;  // cyclic order around the face
  P3 normal;                   // outward
};

// The 6 faces: for axis a and side s, the corners with coordinate a == s, in
// cyclic order.
std::array<Face, 6> MakeFaces() {
  std::array<Face, 6> faces{};
  int f = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      std::vector<int> cs;
      for (int c = 0; c < 8; ++c) {
        if (kMcCornerOffset[c][axis] == side) cs.push_back(c);
      }
      // Walk the 4 corners so that consecutive ones share a cube edge.
      std::array<int, 4> cyc{cs[0], -1, -1, -1};
      std::array<bool, 4> used{true, false, false, false};
      for (int k = 1; k < 4; ++k) {
        for (int m = 0; m < 4; ++m) {
          if (!used[m] && EdgeBetween(cyc[k - 1], cs[m]) >= 0) {
            cyc[k] = cs[m];
            used[m] = true;
            break;
          }
        }
      }
      P3 n{0, 0, 0};
      n[axis] = side == 1 ? 1.0 : -1.0;
      faces[f++] = Face{cyc, n};
    }
  }
  return faces;
}

[[noreturn]] void Fail(const char* what, int config) {
  std::fprintf(stderr, "marching cubes table generation failed: %s (case %d)\n", what, config);
  std::abort();
}

// Least-area triangulation of the polygon `loop` (edge ids) without
// forbidden diagonals, appended to `out` as index triples.
void TriangulateLoop(const std::vector<int>& loop, const std::array<uint8_t, 12>& edge_faces_mask,
                     int config, std::vector<std::array<uint8_t, 3>>* out) {
  const int k = static_cast<int>(loop.size());
  if (k < 3) Fail("loop shorter than 3", config);
  auto forbidden = [&](int i, int j) {
    const int gap = j - i;
    if (gap == 1 || gap == k - 1) return false;  // a loop edge, not a diagonal
    return (edge_faces_mask[loop[i]] & edge_faces_mask[loop[j]]) != 0;
  };
  auto area = [&](int i, int m, int j) {
    const P3 a = EdgeMid(loop[i]);
    const P3 c = Cross(Sub(EdgeMid(loop[m]), a), Sub(EdgeMid(loop[j]), a));
    return 0.5 * std::sqrt(Dot(c, c));
  };
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(k * k, 0.0);
  std::vector<int> split(k * k, -1);
  for (int gap = 2; gap < k; ++gap) {
    for (int i = 0; i + gap < k; ++i) {
      const int j = i + gap;
      if (gap < k - 1 && forbidden(i, j)) {
        cost[i * k + j] = kInf;
        continue;
      }
      double best = kInf;
      int best_m = -1;
      for (int m = i + 1; m < j; ++m) {
        const double c = cost[i * k + m] + cost[m * k + j] + area(i, m, j);
        if (c < best - 1e-12) {
          best = c;
          best_m = m;
        }
      }
      cost[i * k + j] = best;
      split[i * k + j] = best_m;
    }
  }
  if (!(cost[k - 1] < kInf)) Fail("no triangulation without face diagonals", config);
  // Emit (i, m, j) recursively; i < m < j keeps the loop orientation.
  std::vector<std::array<int, 2>> stack = {{0, k - 1}};
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    if (j - i < 2) continue;
    const int m = split[i * k + j];
    out->push_back({static_cast<uint8_t>(loop[i]), static_cast<uint8_t>(loop[m]),
                    static_cast<uint8_t>(loop[j])});
    stack.push_back({m, j});
    stack.push_back({i, m});
  }
}

McCase GenerateCase(int config, const std::array<Face, 6>& faces,
                    const std::array<uint8_t, 12>& edge_faces_mask) {
  auto inside = [&](int c) { return ((config >> c) & 1) != 0; };
  McCase result;
  for (int e = 0; e < 12; ++e) {
    if (inside(kMcEdgeCorners[e][0]) != inside(kMcEdgeCorners[e][1])) {
      result.edge_mask |= static_cast<uint16_t>(1u << e);
    }
  }
  // 1. Oriented segments: next[a] = b for the segment a -> b.
  std::array<int, 12> next;
  next.fill(-1);
  for (const Face& face : faces) {
    const auto& cs = face.corners;
    int changes = 0;
    for (int i = 0; i < 4; ++i) changes += inside(cs[i]) != inside(cs[(i + 1) % 4]);
    // Each segment: two crossed edges and an inside corner it cuts off or
    // keeps on its inside side.
    struct Seg {
      int a, b, inside_corner;
    };
    std::vector<Seg> segs;
    if (changes == 2) {
      std::vector<int> crossed;
      int in_corner = -1;
      for (int i = 0; i < 4; ++i) {
        if (inside(cs[i]) != inside(cs[(i + 1) % 4])) {
          crossed.push_back(EdgeBetween(cs[i], cs[(i + 1) % 4]));
        }
        if (inside(cs[i])) in_corner = cs[i];
      }
      segs.push_back({crossed[0], crossed[1], in_corner});
    } else if (changes == 4) {
      // Ambiguous face: cut off each inside corner separately.
      for (int i = 0; i < 4; ++i) {
        if (!inside(cs[i])) continue;
        segs.push_back(
            {EdgeBetween(cs[(i + 3) % 4], cs[i]), EdgeBetween(cs[i], cs[(i + 1) % 4]), cs[i]});
      }
    }
    for (Seg s : segs) {
      const P3 pa = EdgeMid(s.a), pb = EdgeMid(s.b);
      const P3 mid = {(pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2, (pa[2] + pb[2]) / 2};
      const P3 left = Cross(face.normal, Sub(pb, pa));
      const double side = Dot(left, Sub(CornerPos(s.inside_corner), mid));
      if (side == 0.0) Fail("degenerate segment", config);
      if (side > 0.0) std::swap(s.a, s.b);  // inside must be on the right
      if (next[s.a] != -1) Fail("edge starts two segments", config);
      next[s.a] = s.b;
    }
  }
  // 2. Loops, each started at its smallest edge id.
  std::vector<std::array<uint8_t, 3>> tris;
  std::array<bool, 12> seen{};
  for (int e = 0; e < 12; ++e) {
    const bool crossed = (result.edge_mask >> e) & 1;
    if (crossed != (next[e] != -1)) Fail("crossed edges and segments disagree", config);
    if (!crossed || seen[e]) continue;
    std::vector<int> loop;
    for (int x = e; !seen[x]; x = next[x]) {
      if (x < 0) Fail("open loop", config);
      seen[x] = true;
      loop.push_back(x);
    }
    if (loop.front() != e || next[loop.back()] != e) Fail("loop does not close", config);
    // 3. Triangulate.
    TriangulateLoop(loop, edge_faces_mask, config, &tris);
  }
  if (tris.size() > kMcMaxTrianglesPerCase) Fail("too many triangles", config);
  result.num_triangles = static_cast<uint8_t>(tris.size());
  for (size_t t = 0; t < tris.size(); ++t) result.triangles[t] = tris[t];
  return result;
}

std::array<McCase, 256> GenerateTable() {
  const std::array<Face, 6> faces = MakeFaces();
  // Bit f set when edge e lies on face f.
  std::array<uint8_t, 12> edge_faces_mask{};
  for (int e = 0; e < 12; ++e) {
    for (int f = 0; f < 6; ++f) {
      int on = 0;
      for (int c : faces[f].corners) {
        on += (c == kMcEdgeCorners[e][0]) + (c == kMcEdgeCorners[e][1]);
      }
      if (on == 2) edge_faces_mask[e] |= static_cast<uint8_t>(1u << f);
    }
  }
  std::array<McCase, 256> table{};
  for (int config = 0; config < 256; ++config) {
    table[config] = GenerateCase(config, faces, edge_faces_mask);
  }
  return table;
}

}  // namespace

const std::array<McCase, 256>& MarchingCubesTable() {
  static const std::array<McCase, 256> kTable = GenerateTable();
  return kTable;
}

}  // namespace ngf::geometry
