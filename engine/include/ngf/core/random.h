// Seeded, platform-independent random numbers. std:: distributions are not
// specified bit-exactly across standard libraries, so ngf draws its own from
// SplitMix64-seeded xoshiro256**: the same seed gives the same numbers on every
// machine and compiler. Not thread-safe; give each thread its own Rng
// (e.g. Rng(DeriveSeed(seed, tile_index))).
#ifndef NGF_CORE_RANDOM_H_
#define NGF_CORE_RANDOM_H_

#include <cmath>
#include <cstdint>

namespace ngf {

// Mixes `a` and `b` into a new 64-bit seed (SplitMix64 finaliser).
uint64_t DeriveSeed(uint64_t a, uint64_t b);

class Rng {
 public:
  explicit Rng(uint64_t seed = 0x9E3779B97F4A7C15ull);

  uint64_t NextU64();
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return (NextU64() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  float UniformF() { return static_cast<float>((NextU64() >> 40) * 0x1.0p-24); }
  // Uniform integer in [0, n), n > 0 (Lemire's nearly-divisionless method).
  uint64_t UniformInt(uint64_t n);
  // Standard normal (Box–Muller; caches the second value).
  double Normal();
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  // Cheap approximately-normal draw (mean 0, variance 1): Irwin–Hall sum of four
  // 16-bit uniforms from one 64-bit draw, rescaled; support ±3.46. For pixel
  // noise where the exact tail does not matter.
  float NormalApprox() {
    const uint64_t x = NextU64();
    const float s =
        static_cast<float>((x & 0xFFFF) + ((x >> 16) & 0xFFFF) + ((x >> 32) & 0xFFFF) + (x >> 48));
    // Sum of 4 U[0,1) has mean 2, variance 1/3.
    return (s * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
  }
  bool Bernoulli(double p) { return Uniform() < p; }

  // Full generator state, for save/load.
  struct State {
    uint64_t s[4];
    double cached_normal;
    bool has_cached_normal;
  };
  State state() const;
  void set_state(const State& st);

 private:
  uint64_t s_[4];
  double cached_normal_ = 0;
  bool has_cached_normal_ = false;
};

}  // namespace ngf

#endif  // NGF_CORE_RANDOM_H_
