// A signed distance field sampled on a regular grid, laid out as SDFGen's
// .sdf files (the `textured.sdf` of every GraspNet-1Billion model, read by
// dex-net's SdfFile; io/sdf_file.h reads and writes them).
//
// Node (i, j, k), 0 ≤ i < nx etc., sits at origin + (i, j, k)·dx, with no
// half-cell offset. Values are signed distances in the units of the mesh the
// field was built from (metres for ngf and GraspNet), negative inside the
// surface, positive outside. Storage is x fastest: values[i + nx·(j + ny·k)].
//
// Values are doubles because the text format stores 6 significant digits and
// dex-net computes with the parsed float64 values; an SdfGrid built in memory
// (geometry/sdf_from_mesh.h) is rounded the same way, so it equals its file.
#ifndef NGF_CORE_SDF_GRID_H_
#define NGF_CORE_SDF_GRID_H_

#include <cstddef>
#include <vector>

#include "absl/status/status.h"
#include "ngf/core/types.h"

namespace ngf {

// Largest accepted grid side (GraspNet uses 100) and node count.
inline constexpr int kMaxSdfDim = 1024;
inline constexpr size_t kMaxSdfNodes = size_t{1} << 27;

struct SdfGrid {
  Vec3i dims = Vec3i::Zero();  // nx, ny, nz
  Vec3d origin = Vec3d::Zero();
  double dx = 0;               // node spacing, > 0
  std::vector<double> values;  // x fastest

  size_t num_nodes() const {
    return static_cast<size_t>(dims.x()) * static_cast<size_t>(dims.y()) *
           static_cast<size_t>(dims.z());
  }
  size_t Index(int i, int j, int k) const {
    return static_cast<size_t>(i) +
           static_cast<size_t>(dims.x()) *
               (static_cast<size_t>(j) + static_cast<size_t>(dims.y()) * static_cast<size_t>(k));
  }
  double at(int i, int j, int k) const { return values[Index(i, j, k)]; }
  Vec3d NodePosition(int i, int j, int k) const { return origin + dx * Vec3d(i, j, k); }

  // InvalidArgument naming the field: dims in [1, kMaxSdfDim] with at most
  // kMaxSdfNodes nodes, origin finite, dx finite and > 0, values.size() ==
  // num_nodes() and every value finite.
  absl::Status Validate() const;
};

// `v` as SDFGen prints it (std::ostream's default 6 significant digits) and
// dex-net reads it back: the double nearest to the 6-digit decimal of v.
double RoundToSdfText(double v);

}  // namespace ngf

#endif  // NGF_CORE_SDF_GRID_H_
