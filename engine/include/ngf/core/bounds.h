// Axis-aligned bounding boxes.
#ifndef NGF_CORE_BOUNDS_H_
#define NGF_CORE_BOUNDS_H_

#include <cmath>
#include <limits>
#include <string>

#include "absl/status/status.h"
#include "ngf/core/types.h"

namespace ngf {

template <typename Scalar>
struct AlignedBox3 {
  using Vec = Eigen::Matrix<Scalar, 3, 1>;
  // Default-constructed boxes are empty (min > max) and grow with Extend().
  Vec min = Vec::Constant(std::numeric_limits<Scalar>::max());
  Vec max = Vec::Constant(std::numeric_limits<Scalar>::lowest());

  AlignedBox3() = default;
  AlignedBox3(const Vec& lo, const Vec& hi) : min(lo), max(hi) {}

  bool IsEmpty() const { return (min.array() > max.array()).any(); }
  void Extend(const Vec& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void Extend(const AlignedBox3& b) {
    if (b.IsEmpty()) return;
    Extend(b.min);
    Extend(b.max);
  }
  Vec Size() const { return max - min; }
  Vec Center() const { return (min + max) / Scalar(2); }
  bool Contains(const Vec& p) const {
    return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
  // True when the boxes overlap by more than `margin` on every axis.
  bool Overlaps(const AlignedBox3& o, Scalar margin = 0) const {
    return ((min.array() + margin) < o.max.array()).all() &&
           ((o.min.array() + margin) < max.array()).all();
  }
  AlignedBox3 Padded(Scalar pad) const { return AlignedBox3(min.array() - pad, max.array() + pad); }
  // Grows the box outward so each side is an integer multiple of `step`
  // (used for the field bounds, DESIGN §4).
  AlignedBox3 SnappedOutward(Scalar step) const {
    AlignedBox3 b;
    for (int i = 0; i < 3; ++i) {
      b.min[i] = std::floor(min[i] / step - Scalar(1e-6)) * step;
      b.max[i] = std::ceil(max[i] / step + Scalar(1e-6)) * step;
    }
    return b;
  }
  // OK when min ≤ max on every axis and all values are finite.
  absl::Status Validate() const {
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(min[i]) || !std::isfinite(max[i]) || !(min[i] < max[i])) {
        return absl::InvalidArgumentError("bounds axis " + std::to_string(i) +
                                          " invalid: min=" + std::to_string(min[i]) +
                                          " max=" + std::to_string(max[i]));
      }
    }
    return absl::OkStatus();
  }
};

using Bounds3d = AlignedBox3<double>;
using Bounds3f = AlignedBox3<float>;

}  // namespace ngf

#endif  // NGF_CORE_BOUNDS_H_
