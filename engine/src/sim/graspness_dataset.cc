#include "ngf/sim/graspness_dataset.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/graspness/model_input.h"
#include "ngf/io/file.h"
#include "ngf/io/npy.h"
#include "ngf/sim/rgbd_sensor.h"

namespace ngf::sim {
namespace {

// The arrays of a scene, filled view by view.
struct SceneArrays {
  std::vector<float> inputs, raw, normalized;
  std::vector<uint8_t> mask;
  std::vector<int32_t> views;
  std::vector<double> poses;

  void AddPose(const SE3& T) {
    const Mat4d m = T.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) poses.push_back(m(r, c));
    }
  }
};

absl::Status AddView(const SimWorld& world, const SceneGroundTruth& truth, const SE3& T_W_C,
                     int view, const RgbdSensor& sensor, const RgbdSensor& clean, SceneArrays* a) {
  NGF_ASSIGN_OR_RETURN(const RgbdFrame frame,
                       sensor.Render(world, T_W_C, static_cast<uint64_t>(view)));
  NGF_ASSIGN_OR_RETURN(const std::vector<float> in, graspness::PrepareGraspnessInput(frame));
  a->inputs.insert(a->inputs.end(), in.begin(), in.end());
  NGF_ASSIGN_OR_RETURN(const RgbdFrame truth_frame, clean.Render(world, T_W_C, 0));
  NGF_ASSIGN_OR_RETURN(const PixelGraspness pg, truth.RenderPixelGraspness(truth_frame));
  a->raw.insert(a->raw.end(), pg.raw.vector().begin(), pg.raw.vector().end());
  a->normalized.insert(a->normalized.end(), pg.normalized.vector().begin(),
                       pg.normalized.vector().end());
  a->mask.insert(a->mask.end(), pg.mask.vector().begin(), pg.mask.vector().end());
  a->views.push_back(view);
  a->AddPose(T_W_C);
  return absl::OkStatus();
}

}  // namespace

std::vector<int> DatasetViews(int scene_id, int count, int space_size) {
  std::vector<int> views;
  if (space_size <= 0 || count <= 0) return views;
  count = std::min(count, space_size);
  for (int k = 0; k < count; ++k) {
    const long long v = (static_cast<long long>(k) * space_size / count + scene_id) % space_size;
    views.push_back(static_cast<int>(v));
  }
  std::sort(views.begin(), views.end());
  views.erase(std::unique(views.begin(), views.end()), views.end());
  return views;
}

bool DatasetSceneComplete(const std::string& dir) {
  struct stat st;
  return stat((dir + "/done").c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

absl::Status WriteGraspnessDatasetScene(const SimWorld& world, const SceneGroundTruth& truth,
                                        const PerceptionSpace& space, const std::vector<int>& views,
                                        const CameraIntrinsics& intrinsics, bool noise,
                                        const std::string& dir) {
  NGF_RETURN_IF_ERROR(intrinsics.Validate());
  if (views.empty()) return InvalidArgument("graspness dataset: no views for ", dir);
  SensorConfig config;
  config.intrinsics = intrinsics;
  config.noise = noise;
  SensorConfig clean_config = config;
  clean_config.noise = false;
  const RgbdSensor sensor(config), clean(clean_config);
  SceneArrays a;
  for (int v : views) {
    if (v < 0 || v >= space.size()) {
      return InvalidArgument("graspness dataset: view ", v, " outside [0, ", space.size(), ")");
    }
    NGF_RETURN_IF_ERROR(Annotate(AddView(world, truth, space.pose(v), v, sensor, clean, &a),
                                 absl::StrCat("graspness dataset view ", v)));
  }
  NGF_RETURN_IF_ERROR(io::EnsureDirectory(dir));
  const size_t n = views.size(), w = intrinsics.width, h = intrinsics.height;
  const size_t channels = graspness::kGraspnessInputChannels;
  NGF_RETURN_IF_ERROR(io::WriteNpy(dir + "/inputs.npy", a.inputs, {n, channels, h, w}));
  NGF_RETURN_IF_ERROR(io::WriteNpy(dir + "/graspness_raw.npy", a.raw, {n, h, w}));
  NGF_RETURN_IF_ERROR(io::WriteNpy(dir + "/graspness.npy", a.normalized, {n, h, w}));
  NGF_RETURN_IF_ERROR(io::WriteNpy(dir + "/mask.npy", a.mask, {n, h, w}));
  NGF_RETURN_IF_ERROR(io::WriteNpy(dir + "/views.npy", a.views, {n}));
  NGF_RETURN_IF_ERROR(io::WriteNpy(dir + "/T_W_C.npy", a.poses, {n, 4, 4}));
  const std::vector<double> K = {
      intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1};
  NGF_RETURN_IF_ERROR(io::WriteNpy(dir + "/camK.npy", K, {3, 3}));
  return io::WriteFileAtomic(
      dir + "/done", absl::StrCat(n, " views ", w, "x", h, noise ? " noisy\n" : " clean\n"));
}

}  // namespace ngf::sim
