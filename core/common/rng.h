#pragma once
/// @file
/// Deterministic random numbers. std::uniform_real_distribution is not
/// specified bit-for-bit across standard libraries, so IMAP draws its own
/// doubles from the (fully specified) 64-bit Mersenne Twister: a seed gives the
/// same sequence everywhere, and each request or thread owns its own Rng.

#include <cstdint>
#include <random>

namespace imap {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  /// Uniform in [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

  /// Uniform integer in [0, n), n > 0 (rejection sampling, unbiased).
  std::uint64_t UniformIndex(std::uint64_t n) {
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    std::uint64_t x;
    do {
      x = engine_();
    } while (x >= limit);
    return x % n;
  }

  /// Standard normal draw (Box-Muller, deterministic).
  double Normal();

  /// A seed for a derived stream (e.g. one per candidate or per thread), so
  /// that results do not depend on how work is split between threads.
  static std::uint64_t Derive(std::uint64_t seed, std::uint64_t stream);

  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
};

}  // namespace imap
