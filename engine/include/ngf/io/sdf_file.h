// SDFGen's signed-distance text files (`textured.sdf` of GraspNet-1Billion
// models; the layout is core/sdf_grid.h's), read and written.
//
// Format (dex-net's SdfFile reads exactly this): line 1 `nx ny nz`
// (integers), line 2 `ox oy oz` (the origin), line 3 `dx` (the node spacing),
// then nx·ny·nz lines of one value each, x fastest. Numbers are written as
// SDFGen's std::ostream writes them: 6 significant digits (%g), so a grid
// whose values went through RoundToSdfText survives a write and read exactly.
//
// Reading (a security boundary, DESIGN §9): tokens are separated by any
// whitespace; dims must be in [1, kMaxSdfDim] with at most kMaxSdfNodes
// nodes, and the declared count is checked against the bytes present before
// anything is allocated; origin, dx and every value must be finite numbers
// (dx > 0); exactly nx·ny·nz values, then only whitespace. Errors name the
// file, the field (dims, origin, dx, value N) and the offending text.
#ifndef NGF_IO_SDF_FILE_H_
#define NGF_IO_SDF_FILE_H_

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "ngf/core/sdf_grid.h"

namespace ngf::io {

absl::StatusOr<SdfGrid> ReadSdf(const std::string& path);
// Parses .sdf text held in memory; `name` stands for the file in errors.
absl::StatusOr<SdfGrid> ParseSdf(std::string_view text, const std::string& name);
// Writes `grid` (validated first) atomically.
absl::Status WriteSdf(const std::string& path, const SdfGrid& grid);
// The file text WriteSdf writes.
std::string FormatSdf(const SdfGrid& grid);

}  // namespace ngf::io

#endif  // NGF_IO_SDF_FILE_H_
