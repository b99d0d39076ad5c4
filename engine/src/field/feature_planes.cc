#include "ngf/field/feature_planes.h"

#include <sys/mman.h>

#include <cassert>
#include <cstdint>
#include <cstring>
#include <new>

namespace ngf::field {

namespace detail {
namespace {
constexpr size_t kLargeBytes = size_t{1} << 20;
constexpr size_t kHugePage = size_t{2} << 20;
constexpr size_t kPage = 4096;
size_t RoundUp(size_t x, size_t a) { return (x + a - 1) / a * a; }
}  // namespace

void* AllocateZeroed(size_t bytes) {
  if (bytes < kLargeBytes) {
    void* p = ::operator new(bytes == 0 ? 1 : bytes, std::align_val_t(64));
    std::memset(p, 0, bytes);
    return p;
  }
  const size_t size = RoundUp(bytes, kPage);
  void* raw =
      mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  // Keep exactly [aligned, aligned + size): unmap the unaligned head and the tail.
  const uintptr_t begin = reinterpret_cast<uintptr_t>(raw);
  const uintptr_t aligned = RoundUp(begin, kHugePage);
  if (aligned > begin) munmap(raw, aligned - begin);
  const uintptr_t end = begin + size + kHugePage;
  if (end > aligned + size) munmap(reinterpret_cast<void*>(aligned + size), end - aligned - size);
  void* p = reinterpret_cast<void*>(aligned);
#ifdef MADV_HUGEPAGE
  madvise(p, size, MADV_HUGEPAGE);  // advisory; ignore failures
#endif
  return p;
}

void FreeZeroed(void* p, size_t bytes) {
  if (p == nullptr) return;
  if (bytes < kLargeBytes) {
    ::operator delete(p, std::align_val_t(64));
    return;
  }
  munmap(p, RoundUp(bytes, kPage));
}

}  // namespace detail

FeaturePlanes::FeaturePlanes(const Bounds3f& enlarged_bounds_W, const Vec3i& coarse_grid,
                             const Vec3i& fine_grid)
    : bounds_W_(enlarged_bounds_W), grid_{coarse_grid, fine_grid} {
  uint32_t offset = 0;
  for (int level = 0; level < kLevels; ++level) {
    for (int axes = 0; axes < kPlanesPerLevel; ++axes) {
      const int p = PlaneIndex(level, axes);
      shape_[p] = {grid_[level][PlaneAxisU(axes)], grid_[level][PlaneAxisV(axes)]};
      assert(shape_[p].width >= 2 && shape_[p].height >= 2);
      offset_[p] = offset;
      offset += static_cast<uint32_t>(shape_[p].num_texels());
    }
  }
  num_texels_ = offset;
  data_.assign(static_cast<size_t>(num_texels_) * kChannels, 0.0f);
}

void FeaturePlanes::InitNormal(float std, Rng& rng) {
  for (float& v : data_) v = static_cast<float>(rng.Normal() * std);
}

}  // namespace ngf::field
