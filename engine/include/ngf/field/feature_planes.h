// One set of ESLAM tri-plane features: 2 levels (coarse, fine) × 3 axis planes (xy, xz, yz) ×
// kChannels channels (reference/activengf_eslam.md §1).
//
// Sampling contract (PyTorch grid_sample, bilinear, align_corners=True, padding_mode=border):
// a point p_W is normalised per axis to u = 2·(p − min)/(max − min) − 1 ∈ [−1, 1] inside the
// enlarged box; −1 is the centre of texel 0 and +1 the centre of texel N−1, so the texel
// spacing is (max − min)/(N − 1). Continuous texel coordinates are clamped to [0, N−1], so a
// point outside the box reads (and sends gradients to) the border texels. The xy plane is
// sampled at (x, y), xz at (x, z), yz at (y, z); the first coordinate runs along the plane's
// width. The feature of a level is xy + xz + yz; levels are concatenated, coarse first.
//
// Memory layout: texel-major. Every plane of the set lives in one float array; the plane with
// index PlaneIndex(level, axes) starts at texel plane_offset(plane), and its texel (col, row)
// is texel plane_offset + row·width + col, whose kChannels values are contiguous at
// data()[texel · kChannels + c]. Global texel indices below always mean this set-wide index.
//
// Not thread-safe for writing; concurrent reads are fine.
#ifndef NGF_FIELD_FEATURE_PLANES_H_
#define NGF_FIELD_FEATURE_PLANES_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/types/span.h"
#include "ngf/core/bounds.h"
#include "ngf/core/random.h"
#include "ngf/field/field_config.h"

namespace ngf::field {

namespace detail {
// Zeroed memory on a 64-byte boundary. Blocks of ≥ 1 MiB are mapped anonymously on a 2 MiB
// boundary with transparent huge pages advised (the random texel accesses of the gathers,
// scatters and Adam would otherwise miss the TLB on 4 KiB pages); pages are committed on first
// touch. Throws std::bad_alloc.
void* AllocateZeroed(size_t bytes);
void FreeZeroed(void* p, size_t bytes);

// std::allocator-compatible front end of AllocateZeroed for the plane storage.
template <typename T>
struct CacheAlignedAllocator {
  using value_type = T;
  CacheAlignedAllocator() = default;
  template <typename U>
  CacheAlignedAllocator(const CacheAlignedAllocator<U>&) {}  // NOLINT(runtime/explicit)
  T* allocate(size_t n) { return static_cast<T*>(AllocateZeroed(n * sizeof(T))); }
  void deallocate(T* p, size_t n) { FreeZeroed(p, n * sizeof(T)); }
  friend bool operator==(const CacheAlignedAllocator&, const CacheAlignedAllocator&) {
    return true;
  }
};
}  // namespace detail

enum PlaneAxes : int { kXY = 0, kXZ = 1, kYZ = 2 };
// Plane index within a set: level-major (coarse xy, xz, yz, fine xy, xz, yz); kPlanesPerLevel,
// kPlanesPerSet: layout.h.
constexpr int PlaneIndex(int level, int axes) { return level * kPlanesPerLevel + axes; }
// The W axes (0 = x, 1 = y, 2 = z) along a plane's width and height.
constexpr int PlaneAxisU(int axes) { return axes == kYZ ? 1 : 0; }
constexpr int PlaneAxisV(int axes) { return axes == kXY ? 1 : 2; }

struct PlaneShape {
  int width = 0;   // texels along the first sampling coordinate
  int height = 0;  // texels along the second
  int num_texels() const { return width * height; }
  friend bool operator==(const PlaneShape&, const PlaneShape&) = default;
};

class FeaturePlanes {
 public:
  FeaturePlanes() = default;
  // Zero-valued planes over `enlarged_bounds_W` with grid shapes `coarse_grid`, `fine_grid`
  // ((Nx, Ny, Nz) per level, each ≥ 2; see FieldConfig::GridShape).
  FeaturePlanes(const Bounds3f& enlarged_bounds_W, const Vec3i& coarse_grid,
                const Vec3i& fine_grid);

  // Fills every value with N(0, std²) draws from `rng` (texel-major order).
  void InitNormal(float std, Rng& rng);

  const Bounds3f& bounds_W() const { return bounds_W_; }
  const Vec3i& grid(int level) const { return grid_[level]; }
  PlaneShape shape(int plane) const { return shape_[plane]; }
  uint32_t plane_offset(int plane) const { return offset_[plane]; }
  // Texels over all six planes.
  uint32_t num_texels() const { return num_texels_; }
  size_t num_values() const { return data_.size(); }

  absl::Span<float> data() { return absl::MakeSpan(data_); }
  absl::Span<const float> data() const { return data_; }
  float* texel(uint32_t t) { return data_.data() + static_cast<size_t>(t) * kChannels; }
  const float* texel(uint32_t t) const { return data_.data() + static_cast<size_t>(t) * kChannels; }

 private:
  Bounds3f bounds_W_;
  std::array<Vec3i, kLevels> grid_{Vec3i::Zero(), Vec3i::Zero()};
  std::array<PlaneShape, kPlanesPerSet> shape_{};
  std::array<uint32_t, kPlanesPerSet> offset_{};
  uint32_t num_texels_ = 0;
  std::vector<float, detail::CacheAlignedAllocator<float>> data_;  // 64-byte aligned
};

}  // namespace ngf::field

#endif  // NGF_FIELD_FEATURE_PLANES_H_
