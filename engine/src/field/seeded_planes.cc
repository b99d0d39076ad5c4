#include "ngf/field/seeded_planes.h"

#include <cstring>
#include <map>
#include <mutex>
#include <tuple>

#include "ngf/core/random.h"
#include "ngf/field/field.h"

namespace ngf::field {
namespace {

// Everything the seeded values depend on, compared bit for bit.
struct Key {
  std::array<uint32_t, 8> bits;  // enlarged bounds (6 floats), init_std, branch
  std::array<int, 6> grids;      // coarse and fine (Nx, Ny, Nz)
  uint64_t seed;
  bool operator<(const Key& o) const {
    return std::tie(bits, grids, seed) < std::tie(o.bits, o.grids, o.seed);
  }
};

uint32_t Bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof(u));
  return u;
}

}  // namespace

std::shared_ptr<const FeaturePlanes> SeededPlanes(const FieldConfig& config, int branch,
                                                  float init_std, uint64_t seed) {
  const bool color = branch == kAppearanceBranch;
  const Bounds3f bounds_W = config.EnlargedBounds();
  const Vec3i coarse = config.GridShape(color ? config.color_coarse_res_m : config.coarse_res_m);
  const Vec3i fine = config.GridShape(color ? config.color_fine_res_m : config.fine_res_m);
  Key key{{Bits(bounds_W.min.x()), Bits(bounds_W.min.y()), Bits(bounds_W.min.z()),
           Bits(bounds_W.max.x()), Bits(bounds_W.max.y()), Bits(bounds_W.max.z()), Bits(init_std),
           static_cast<uint32_t>(branch)},
          {coarse.x(), coarse.y(), coarse.z(), fine.x(), fine.y(), fine.z()},
          seed};

  static std::mutex mu;
  static std::map<Key, std::weak_ptr<const FeaturePlanes>> cache;
  std::lock_guard<std::mutex> lock(mu);  // one thread draws; the others wait and share
  if (auto it = cache.find(key); it != cache.end()) {
    if (std::shared_ptr<const FeaturePlanes> planes = it->second.lock()) return planes;
  }
  for (auto it = cache.begin(); it != cache.end();) {  // forget what no one holds
    it = it->second.expired() ? cache.erase(it) : std::next(it);
  }
  auto planes = std::make_shared<FeaturePlanes>(bounds_W, coarse, fine);
  Rng rng(DeriveSeed(seed, static_cast<uint64_t>(branch)));
  planes->InitNormal(init_std, rng);
  cache[key] = planes;
  return planes;
}

}  // namespace ngf::field
