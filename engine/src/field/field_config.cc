#include "ngf/field/field_config.h"

#include <cmath>
#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"

namespace ngf::field {
namespace {

// Forces rounding to float32 between operations: the build contracts a·b + c into an FMA
// (GCC's default -ffp-contract=fast), which would change the enlarged bounds and grid sizes
// that PyTorch computes with separate float32 operations.
float Round(float x) {
  volatile float v = x;
  return v;
}

constexpr const char* kAxisName[3] = {"x", "y", "z"};

absl::Status CheckPositive(const char* name, float value) {
  if (!std::isfinite(value) || !(value > 0)) {
    return InvalidArgument("FieldConfig.", name, "=", value, ": must be finite and > 0");
  }
  return absl::OkStatus();
}

// Planes beyond this many floats per set would overflow the 32-bit texel offsets (and memory).
constexpr double kMaxValuesPerSet = 1u << 30;

}  // namespace

Bounds3f FieldConfig::EnlargedBounds() const {
  Bounds3f b = bounds_W;
  for (int i = 0; i < 3; ++i) {
    const float len = Round(bounds_W.max[i] - bounds_W.min[i]);
    const float q = Round(len / bound_dividable_m);
    const int steps = static_cast<int>(q) + 1;
    const float grown = Round(static_cast<float>(steps) * bound_dividable_m);
    b.max[i] = Round(grown + bounds_W.min[i]);
  }
  return b;
}

Vec3i FieldConfig::GridShape(float res_m) const {
  const Bounds3f b = EnlargedBounds();
  Vec3i n;
  for (int i = 0; i < 3; ++i) {
    const float len = Round(b.max[i] - b.min[i]);
    n[i] = static_cast<int>(Round(len / res_m));
  }
  return n;
}

uint64_t FieldConfig::NumPlaneValues() const {
  // Branches: geometry and graspness on the geometry resolutions, appearance on the colour ones.
  uint64_t total = 0;
  for (const float res :
       {coarse_res_m, fine_res_m, coarse_res_m, fine_res_m, color_coarse_res_m, color_fine_res_m}) {
    const Vec3i g = GridShape(res);
    total += (uint64_t(g.x()) * g.y() + uint64_t(g.x()) * g.z() + uint64_t(g.y()) * g.z()) *
             static_cast<uint64_t>(channels);
  }
  return total;
}

absl::Status FieldConfig::Validate() const {
  for (int i = 0; i < 3; ++i) {
    const float lo = bounds_W.min[i], hi = bounds_W.max[i];
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
      return InvalidArgument("FieldConfig.bounds_W axis ", kAxisName[i], ": min=", lo, " max=", hi,
                             " (need finite min < max)");
    }
  }
  NGF_RETURN_IF_ERROR(CheckPositive("bound_dividable_m", bound_dividable_m));
  NGF_RETURN_IF_ERROR(CheckPositive("coarse_res_m", coarse_res_m));
  NGF_RETURN_IF_ERROR(CheckPositive("fine_res_m", fine_res_m));
  NGF_RETURN_IF_ERROR(CheckPositive("color_coarse_res_m", color_coarse_res_m));
  NGF_RETURN_IF_ERROR(CheckPositive("color_fine_res_m", color_fine_res_m));
  NGF_RETURN_IF_ERROR(CheckPositive("beta_init", beta_init));
  if (channels != kChannels) {
    return InvalidArgument("FieldConfig.channels=", channels, ": only ", kChannels,
                           " is supported (the fast path is compiled for it)");
  }
  if (!std::isfinite(init_std) || init_std < 0) {
    return InvalidArgument("FieldConfig.init_std=", init_std, ": must be finite and >= 0");
  }
  const Bounds3f b = EnlargedBounds();
  for (int i = 0; i < 3; ++i) {
    const double len = static_cast<double>(b.max[i]) - b.min[i];
    if (!(len < 1e4)) {
      return InvalidArgument("FieldConfig.bounds_W axis ", kAxisName[i], ": enlarged length ", len,
                             " m is too large");
    }
  }
  struct Pair {
    const char* coarse_name;
    float coarse;
    const char* fine_name;
    float fine;
  };
  const Pair pairs[2] = {
      {"coarse_res_m", coarse_res_m, "fine_res_m", fine_res_m},
      {"color_coarse_res_m", color_coarse_res_m, "color_fine_res_m", color_fine_res_m}};
  for (const Pair& p : pairs) {
    double values = 0;
    for (int level = 0; level < 2; ++level) {
      const char* name = level == 0 ? p.coarse_name : p.fine_name;
      const float res = level == 0 ? p.coarse : p.fine;
      // Compare in double first so that huge counts cannot overflow the int conversion.
      for (int i = 0; i < 3; ++i) {
        const double n = (static_cast<double>(b.max[i]) - b.min[i]) / res;
        if (n > 1e6) {
          return InvalidArgument("FieldConfig.", name, "=", res, " gives ", n, " texels along ",
                                 kAxisName[i], " (limit 1e6)");
        }
      }
      const Vec3i g = GridShape(res);
      for (int i = 0; i < 3; ++i) {
        if (g[i] < 2) {
          return InvalidArgument("FieldConfig.", name, "=", res, " gives ", g[i],
                                 " texel(s) along ", kAxisName[i], " (enlarged length ",
                                 b.max[i] - b.min[i], " m); need at least 2");
        }
      }
      values += (static_cast<double>(g.x()) * g.y() + static_cast<double>(g.x()) * g.z() +
                 static_cast<double>(g.y()) * g.z()) *
                kChannels;
    }
    if (values > kMaxValuesPerSet) {
      return InvalidArgument("FieldConfig.", p.fine_name, "=", p.fine, " gives ", values,
                             " plane floats per set (limit ", kMaxValuesPerSet, ")");
    }
  }
  return absl::OkStatus();
}

}  // namespace ngf::field
