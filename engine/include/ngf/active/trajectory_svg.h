// A top-down figure of camera trajectories over the perception space (paper Fig. 9) as SVG:
// every candidate camera centre as a grey dot, each trajectory as a coloured line from its
// start (a ring) through its views (numbered dots), x right and y up in the table frame W.
// Thread safety: pure function.
#ifndef NGF_ACTIVE_TRAJECTORY_SVG_H_
#define NGF_ACTIVE_TRAJECTORY_SVG_H_

#include <string>
#include <vector>

#include "ngf/core/types.h"

namespace ngf::active {

struct Trajectory {
  std::string label;
  std::vector<Vec3d> centers_W;  // camera centres in order, metres
};

std::string TrajectorySvg(const std::vector<Vec3d>& all_centers_W,
                          const std::vector<Trajectory>& trajectories, const std::string& title);

}  // namespace ngf::active

#endif  // NGF_ACTIVE_TRAJECTORY_SVG_H_
