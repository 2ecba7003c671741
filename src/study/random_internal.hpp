// The study's random numbers, the same on every platform and in every language: splitmix64 and
// xoshiro256** (Vigna, https://prng.di.unimi.it/), an unbiased bounded draw by rejection and a
// Fisher–Yates shuffle. Nothing here uses the standard library's distributions or std::shuffle,
// whose results differ between implementations (docs/study.md, "Trials and assignment").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace keypose::study::detail {

inline constexpr std::uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ULL;

/// splitmix64's output function: a bijection of 64-bit words (mix64(0) = 0).
constexpr std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// One step of splitmix64: advances `state` by the golden gamma and returns its mix.
constexpr std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  state += kGoldenGamma;
  return mix64(state);
}

/// xoshiro256** 1.0.
class Xoshiro256ss {
 public:
  /// State: four successive splitmix64 outputs from `seed` (Vigna's recommended seeding).
  explicit constexpr Xoshiro256ss(std::uint64_t seed) noexcept {
    std::uint64_t sm = seed;
    for (auto& word : s_) word = splitmix64(sm);
  }

  constexpr std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform on {0, …, n − 1}, n ≥ 1, without bias: outputs below 2^64 mod n are drawn again, so
  /// that the ones kept are a whole number of copies of the n residues.
  constexpr std::uint64_t bounded(std::uint64_t n) noexcept {
    const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n
    for (;;) {
      const std::uint64_t x = next();
      if (x >= threshold) return x % n;
    }
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
    return (x << k) | (x >> (64 - k));
  }
  std::array<std::uint64_t, 4> s_{};
};

/// The generator of participant p: seeded with seed XOR mix64(p) (p = 0 gives the seed itself;
/// distinct participants of one study get distinct seeds, mix64 being a bijection).
inline Xoshiro256ss participant_generator(std::uint64_t seed, std::uint64_t participant) noexcept {
  return Xoshiro256ss(seed ^ mix64(participant));
}

/// Fisher–Yates (Durstenfeld): for i = n − 1 down to 1, swap item i with item bounded(i + 1).
template <typename T>
void shuffle(std::vector<T>& items, Xoshiro256ss& rng) {
  for (std::size_t i = items.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(rng.bounded(i));
    std::swap(items[i - 1], items[j]);
  }
}

}  // namespace keypose::study::detail
