// 64-bit FNV-1a: the content hash of ngf's caches (label files, cache keys of meshes and
// parameters) and the checksum that cache readers verify before trusting a file. Not
// cryptographic: it detects corruption (a flipped byte, a torn write), not tampering.
#ifndef NGF_CORE_CHECKSUM_H_
#define NGF_CORE_CHECKSUM_H_

#include <cstddef>
#include <cstdint>

namespace ngf {

inline constexpr uint64_t kFnv1aOffset = 0xcbf29ce484222325ull;
inline constexpr uint64_t kFnv1aPrime = 0x100000001b3ull;

// Continues the hash `h` over n bytes at p (start from kFnv1aOffset).
inline uint64_t Fnv1a64(const void* p, size_t n, uint64_t h = kFnv1aOffset) {
  const unsigned char* b = static_cast<const unsigned char*>(p);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * kFnv1aPrime;
  return h;
}

}  // namespace ngf

#endif  // NGF_CORE_CHECKSUM_H_
