// Sums in a fixed order that still runs fast: four interleaved partial sums.
#pragma once

#include <cstddef>

namespace keypose::detail {

/// term(0) + … + term(count − 1) as four partial sums (i mod 4), then ((s0 + s1) + (s2 + s3)):
/// a fixed order, so the same numbers on every machine and build, and four independent chains of
/// adds instead of one long one. Always inlined: a hot loop's versions (simd_internal.hpp) carry
/// it into each instruction set.
template <class Term>
[[gnu::always_inline]] inline double sum_in_fours(std::size_t count, Term term) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  std::size_t i = 0;
  for (; i + 4 <= count; i += 4) {
    s0 += term(i);
    s1 += term(i + 1);
    s2 += term(i + 2);
    s3 += term(i + 3);
  }
  for (; i < count; ++i) s0 += term(i);
  return (s0 + s1) + (s2 + s3);
}

}  // namespace keypose::detail
