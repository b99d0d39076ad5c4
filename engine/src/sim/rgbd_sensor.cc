#include "ngf/sim/rgbd_sensor.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "ngf/core/random.h"
#include "ngf/core/status.h"

namespace ngf::sim {

absl::Status RgbdSensor::RenderHits(const SimWorld& world, const SE3& T_W_C,
                                    geometry::RayHits* hits) const {
  NGF_RETURN_IF_ERROR(config_.intrinsics.Validate());
  auto pose = SE3::FromMatrix(T_W_C.matrix());
  if (!pose.ok()) return Annotate(pose.status(), "sensor T_W_C");
  world.ray_scene().CastCamera(config_.intrinsics, T_W_C, hits);
  return absl::OkStatus();
}

absl::StatusOr<RgbdFrame> RgbdSensor::Render(const SimWorld& world, const SE3& T_W_C,
                                             uint64_t frame_seed) const {
  // Reused across calls on this thread: a 1280x720 hit buffer is ~30 MB, and
  // fresh pages would cost more than the shading.
  // (A reference, so the TBB workers below see this thread's buffer.)
  thread_local geometry::RayHits thread_hits;
  geometry::RayHits& hits = thread_hits;
  NGF_RETURN_IF_ERROR(RenderHits(world, T_W_C, &hits));
  const CameraIntrinsics& K = config_.intrinsics;
  const int W = K.width, H = K.height;
  const SensorNoiseModel& nm = config_.noise_model;
  const bool noisy = config_.noise;
  const uint64_t seed = DeriveSeed(config_.seed, frame_seed);
  const Vec3f light = config_.light_direction_W.normalized().cast<float>();
  const float ambient = static_cast<float>(config_.ambient);
  const float cos_grazing = static_cast<float>(std::cos(nm.grazing_angle_deg * M_PI / 180.0));
  const Eigen::Matrix3f R = T_W_C.R().cast<float>();
  const Vec3f origin = T_W_C.t().cast<float>();
  const float fcx = static_cast<float>(K.cx), fcy = static_cast<float>(K.cy);
  const float inv_fx = static_cast<float>(1.0 / K.fx), inv_fy = static_cast<float>(1.0 / K.fy);

  RgbdFrame frame;
  frame.intrinsics = K;
  frame.T_W_C = T_W_C;
  frame.depth_m = DepthImage(W, H, 1, 0.0f);
  frame.rgb = ColorImage(W, H, 3, 0);
  frame.label = LabelImage(W, H, 1, 0);
  // Clean depth first (needed whole for the edge test), then noise per row.
  DepthImage clean(W, H, 1, 0.0f);
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      Rng rng(DeriveSeed(seed, static_cast<uint64_t>(v) * 2 + 1));
      for (int u = 0; u < W; ++u) {
        const size_t i = static_cast<size_t>(v) * W + u;
        if (!hits.hit(i)) continue;
        const float z = hits.t[i];
        clean.at(u, v) = z;
        frame.label.at(u, v) = static_cast<uint8_t>(std::min<uint32_t>(hits.geometry_id[i], 255));
        const Vec3f ray = R * Vec3f((u - fcx) * inv_fx, (v - fcy) * inv_fy, 1.0f);
        const Vec3f dir = ray.normalized();
        Vec3f n = hits.normal[i];
        if (n.dot(dir) > 0) n = -n;  // shade the side facing the camera
        const Vec3f p = origin + z * ray;
        const Vec3f albedo = world.Albedo(hits.geometry_id[i], hits.primitive_id[i], hits.uv[i], p);
        const float shade = ambient + (1.0f - ambient) * std::max(0.0f, n.dot(light));
        for (int c = 0; c < 3; ++c) {
          float value = albedo[c] * shade * 255.0f;
          if (noisy) value += rng.NormalApprox() * static_cast<float>(nm.color_noise_stddev);
          frame.rgb.at(u, v, c) = static_cast<uint8_t>(std::clamp(value + 0.5f, 0.0f, 255.0f));
        }
        if (noisy && -n.dot(dir) < cos_grazing) clean.at(u, v) = -z;  // mark grazing dropout
      }
    }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      Rng rng(DeriveSeed(seed, static_cast<uint64_t>(v) * 2 + 2));
      for (int u = 0; u < W; ++u) {
        const float raw = clean.at(u, v);
        if (raw == 0.0f) continue;
        const float z = std::abs(raw);
        if (!noisy) {
          frame.depth_m.at(u, v) = z;
          continue;
        }
        // Draw every random number unconditionally so realisations stay aligned.
        const double edge_draw = rng.Uniform();
        const double speckle_draw = rng.Uniform();
        const double gauss = rng.NormalApprox();
        if (raw < 0.0f) continue;  // grazing
        if (z < nm.min_range_m || z > nm.max_range_m) continue;
        bool edge = false;
        for (int dv = -1; dv <= 1 && !edge; ++dv) {
          for (int du = -1; du <= 1; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
            const float q = std::abs(clean.at(uu, vv));
            if (q > 0.0f && q < z - nm.edge_jump_m) {
              edge = true;
              break;
            }
          }
        }
        if (edge && edge_draw < nm.edge_dropout_probability) continue;
        if (speckle_draw < nm.random_dropout_probability) continue;
        const double sigma = nm.axial_base_m + nm.axial_quadratic_per_m * z * z;
        frame.depth_m.at(u, v) = static_cast<float>(std::max(1e-4, z + sigma * gauss));
      }
    }
  });
  return frame;
}

}  // namespace ngf::sim
