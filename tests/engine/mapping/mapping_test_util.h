// Shared helpers of the mapping tests.
#ifndef NGF_TESTS_ENGINE_MAPPING_MAPPING_TEST_UTIL_H_
#define NGF_TESTS_ENGINE_MAPPING_MAPPING_TEST_UTIL_H_

#include "ngf/core/image.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/mapping/mapper.h"

namespace ngf::mapping::testing {

// A small box around the sphere scene and few iterations, graspness trained, two slots.
inline MapperConfig SmallConfig() {
  MapperConfig c;
  c.field.bounds_W = Bounds3f(Vec3f(-0.15f, -0.15f, -0.01f), Vec3f(0.15f, 0.15f, 0.15f));
  c.first_view_iterations = 20;
  c.iterations_per_phase = 10;
  c.train_graspness = true;
  c.seed = 3;
  c.num_slots = 2;
  return c;
}

// A graspness target: `value` on the frame's object pixels, 0 elsewhere.
inline FloatImage ObjectTarget(const RgbdFrame& f, float value) {
  FloatImage target(f.depth_m.width(), f.depth_m.height(), 1, 0.0f);
  for (size_t i = 0; i < target.num_pixels(); ++i) {
    target.data()[i] = f.label.data()[i] ? value : 0.0f;
  }
  return target;
}

}  // namespace ngf::mapping::testing

#endif  // NGF_TESTS_ENGINE_MAPPING_MAPPING_TEST_UTIL_H_
