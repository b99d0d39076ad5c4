// A simulated RealSense-like RGB-D camera over a SimWorld, ray-cast with Embree.
//
// Depth is the z-depth of the first surface along each pixel-centre ray.
// The noise model (SensorNoiseModel; every constant documented there) adds,
// in this order, with a per-frame seed so results are reproducible:
//  1. range limits: depth outside [min_range_m, max_range_m] → 0;
//  2. grazing-angle dropout: angle between the viewing ray and the surface
//     normal above grazing_angle_deg → 0 (stereo matching fails there);
//  3. edge dropout: a pixel whose 3×3 neighbourhood holds a surface nearer by
//     more than edge_jump_m lies on the far side of an occluding edge (the
//     stereo shadow band) and is dropped with probability edge_dropout_probability;
//  4. speckle dropout with probability random_dropout_probability;
//  5. axial Gaussian noise σ(z) = axial_base_m + axial_quadratic_per_m·z²
//     (z in m), as stereo depth error grows with z² (drawn with
//     Rng::NormalApprox: unit variance, tails cut at ±3.46σ).
// Colour: albedo (vertex colours, table texture) × (ambient + (1 − ambient)·
// max(0, n·l)) with a fixed light direction, plus Gaussian pixel noise when
// noise is on. Labels: 0 table/background, object id + 1.
// Noise off (`SensorConfig::noise = false`) gives exactly the ray-cast depth.
#ifndef NGF_SIM_RGBD_SENSOR_H_
#define NGF_SIM_RGBD_SENSOR_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/geometry/ray_caster.h"
#include "ngf/sim/sim_world.h"

namespace ngf::sim {

struct SensorNoiseModel {
  double axial_base_m = 0.0005;           // σ at z → 0
  double axial_quadratic_per_m = 0.0015;  // σ(0.45 m) ≈ 0.8 mm, σ(1 m) = 2 mm
  double grazing_angle_deg = 75.0;
  double edge_jump_m = 0.015;
  double edge_dropout_probability = 0.5;
  double random_dropout_probability = 0.002;
  double min_range_m = 0.15;  // D435 minimum depth at 1280×720
  double max_range_m = 3.0;
  double color_noise_stddev = 2.0;  // 8-bit levels
};

struct SensorConfig {
  CameraIntrinsics intrinsics = CameraIntrinsics::RealSenseD435();
  bool noise = true;
  SensorNoiseModel noise_model;
  uint64_t seed = 0;                               // combined with the per-frame seed
  Vec3d light_direction_W = Vec3d(0.3, 0.2, 1.0);  // towards the light
  double ambient = 0.35;
};

class RgbdSensor {
 public:
  explicit RgbdSensor(const SensorConfig& config = {}) : config_(config) {}
  const SensorConfig& config() const { return config_; }

  // Renders depth, colour and labels at pose T_W_C. `frame_seed` selects the
  // noise realisation (use the view index for reproducible exports).
  absl::StatusOr<RgbdFrame> Render(const SimWorld& world, const SE3& T_W_C,
                                   uint64_t frame_seed = 0) const;
  // The raw ray-cast hits of the same camera (row-major pixels).
  absl::Status RenderHits(const SimWorld& world, const SE3& T_W_C, geometry::RayHits* hits) const;

 private:
  SensorConfig config_;
};

}  // namespace ngf::sim

#endif  // NGF_SIM_RGBD_SENSOR_H_
