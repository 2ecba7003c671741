#include "keypose/score/alignment.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "keypose/error.hpp"

namespace keypose::score {

namespace {

std::string lower(std::string_view text) {
  std::string s(text);
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string rate_words() {
  std::ostringstream ss;
  ss << "native or a rate in (0, " << kMaxScoreRateHz << "] Hz";
  return ss.str();
}

void check_sizes(std::span<const double> positions, std::size_t frames, std::size_t points) {
  if (positions.size() != frames * points * 3) {
    std::ostringstream ss;
    ss << "positions: expected frames × points × 3 = " << frames << " × " << points << " × 3 values, got "
       << positions.size();
    throw InputError(ss.str());
  }
}

double distance(const double* a, const double* b) {
  const double dx = a[0] - b[0];
  const double dy = a[1] - b[1];
  const double dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

/// Non-finite samples of each coordinate replaced by linear interpolation in frame index between
/// that coordinate's nearest finite samples, held at either end (NumPy's np.interp). Returns the
/// number of samples filled; throws InputError for a coordinate with no finite sample.
std::size_t fill_non_finite(std::vector<double>& p, std::size_t frames, std::size_t points) {
  const std::size_t stride = points * 3;
  std::size_t filled = 0;
  for (std::size_t c = 0; c < stride; ++c) {
    std::size_t prev = frames;  // the last finite frame seen (frames = none yet)
    std::size_t first_gap = 0;  // first frame of the current run of non-finite samples
    bool in_gap = false;
    for (std::size_t f = 0; f <= frames; ++f) {
      const bool finite = f < frames && std::isfinite(p[f * stride + c]);
      if (f < frames && !finite) {
        if (!in_gap) first_gap = f;
        in_gap = true;
        continue;
      }
      if (in_gap) {
        if (prev == frames && f == frames) {
          std::ostringstream ss;
          ss << "positions: point " << c / 3 << " has no finite sample of coordinate " << "xyz"[c % 3];
          throw InputError(ss.str());
        }
        for (std::size_t g = first_gap; g < f; ++g) {
          double v = 0.0;
          if (prev == frames) {
            v = p[f * stride + c];
          } else if (f == frames) {
            v = p[prev * stride + c];
          } else {
            const double y0 = p[prev * stride + c];
            const double y1 = p[f * stride + c];
            const double w = static_cast<double>(g - prev) / static_cast<double>(f - prev);
            v = y0 + w * (y1 - y0);
          }
          p[g * stride + c] = v;
          ++filled;
        }
        in_gap = false;
      }
      if (f < frames) prev = f;
    }
  }
  return filled;
}

/// Σ a[0 … n), in NumPy's order (its pairwise summation: eight running sums over blocks of eight,
/// combined as a tree, then the rest one by one; halved recursively beyond 128), so that exact ties
/// (a linearly filled stretch moves at a constant speed) break as they break in NumPy.
double numpy_sum(const double* a, std::size_t n) {
  if (n < 8) {
    double res = 0.0;
    for (std::size_t i = 0; i < n; ++i) res += a[i];
    return res;
  }
  if (n <= 128) {
    double r[8] = {};
    for (std::size_t j = 0; j < 8; ++j) r[j] = a[j];
    std::size_t i = 8;
    for (; i < n - (n % 8); i += 8) {
      for (std::size_t j = 0; j < 8; ++j) r[j] += a[i + j];
    }
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += a[i];
    return res;
  }
  std::size_t n2 = n / 2;
  n2 -= n2 % 8;
  return numpy_sum(a, n2) + numpy_sum(a + n2, n - n2);
}

std::size_t nearest_squared(std::size_t x, std::span<const std::size_t> sorted) {
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), x);
  std::size_t best = std::numeric_limits<std::size_t>::max();
  if (it != sorted.end()) best = *it - x;
  if (it != sorted.begin()) best = std::min(best, x - *(it - 1));
  return best * best;
}

}  // namespace

const char* to_string(Variant variant) noexcept {
  return variant == Variant::fact ? "fact" : "bailando";
}

Variant parse_variant(std::string_view text) {
  const std::string s = lower(text);
  if (s == "fact") return Variant::fact;
  if (s == "bailando") return Variant::bailando;
  throw OptionError("variant: must be fact or bailando, got \"" + std::string(text) + "\"");
}

void Options::validate() const {
  if (!(rate_hz == 0.0 || (rate_hz > 0.0 && rate_hz <= kMaxScoreRateHz))) {
    std::ostringstream ss;
    ss << "score_rate: must be " << rate_words() << ", got " << rate_hz;
    throw OptionError(ss.str());
  }
}

double parse_score_rate(std::string_view text) {
  if (lower(text) == "native") return 0.0;
  double v = 0.0;
  const char* begin = text.data() + (text.starts_with('+') ? 1 : 0);
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  if (ec != std::errc() || ptr != end || begin == end || !std::isfinite(v) || v <= 0.0 ||
      v > kMaxScoreRateHz) {
    throw OptionError("score_rate: must be " + rate_words() + ", got " + std::string(text));
  }
  return v;
}

std::size_t resampled_frames(std::size_t frames, double rate_hz, double out_rate_hz) {
  if (frames == 0) return 0;
  const double last_s = static_cast<double>(frames - 1) / rate_hz;
  auto n = static_cast<std::size_t>(std::floor(last_s * out_rate_hz)) + 1;
  while (static_cast<double>(n) / out_rate_hz <= last_s) ++n;
  while (n > 1 && static_cast<double>(n - 1) / out_rate_hz > last_s) --n;
  return n;
}

std::vector<double> resample_cubic(std::span<const double> positions, std::size_t frames,
                                   std::size_t points, double rate_hz, double out_rate_hz) {
  check_sizes(positions, frames, points);
  const std::size_t n_out = resampled_frames(frames, rate_hz, out_rate_hz);
  const std::size_t stride = points * 3;
  std::vector<double> out(n_out * stride, 0.0);
  if (frames == 0) return out;
  if (frames == 1) {
    std::copy(positions.begin(), positions.end(), out.begin());
    return out;
  }
  const double h = 1.0 / rate_hz;
  // Natural spline: M_0 = M_{n−1} = 0 and M_{k−1} + 4 M_k + M_{k+1} = 6 (y_{k+1} − 2 y_k + y_{k−1}) / h²
  // for the inner knots, solved by the Thomas algorithm (the same elimination for every column).
  const std::size_t inner = frames - 2;
  std::vector<double> cprime(inner, 0.0);
  for (std::size_t k = 0; k < inner; ++k) cprime[k] = 1.0 / (4.0 - (k == 0 ? 0.0 : cprime[k - 1]));
  // Where each output time falls: segment k and the distances to its ends.
  std::vector<std::size_t> seg(n_out, 0);
  std::vector<double> a(n_out, 0.0), b(n_out, 0.0);  // t − x_k, x_{k+1} − t
  for (std::size_t i = 0; i < n_out; ++i) {
    const double t = static_cast<double>(i) / out_rate_hz;
    auto k = static_cast<std::size_t>(std::max(0.0, std::floor(t * rate_hz)));
    k = std::min(k, frames - 2);
    seg[i] = k;
    a[i] = t - static_cast<double>(k) / rate_hz;
    b[i] = static_cast<double>(k + 1) / rate_hz - t;
  }
  std::vector<double> m(frames, 0.0), d(inner, 0.0);
  const double six_over_h2 = 6.0 / (h * h);
  for (std::size_t c = 0; c < stride; ++c) {
    auto y = [&](std::size_t k) { return positions[k * stride + c]; };
    for (std::size_t k = 0; k < inner; ++k) {
      const double rhs = six_over_h2 * (y(k + 2) - 2.0 * y(k + 1) + y(k));
      d[k] = (rhs - (k == 0 ? 0.0 : d[k - 1])) * cprime[k];
    }
    m[0] = 0.0;
    m[frames - 1] = 0.0;
    for (std::size_t k = inner; k-- > 0;) {
      m[k + 1] = d[k] - cprime[k] * (k + 1 < inner ? m[k + 2] : 0.0);
    }
    for (std::size_t i = 0; i < n_out; ++i) {
      const std::size_t k = seg[i];
      const double ai = a[i], bi = b[i];
      const double v = m[k] * bi * bi * bi / (6.0 * h) + m[k + 1] * ai * ai * ai / (6.0 * h) +
                       (y(k) / h - m[k] * h / 6.0) * bi + (y(k + 1) / h - m[k + 1] * h / 6.0) * ai;
      out[i * stride + c] = v;
    }
  }
  return out;
}

std::vector<double> fact_envelope(std::span<const double> positions, std::size_t frames,
                                  std::size_t points) {
  check_sizes(positions, frames, points);
  const std::size_t stride = points * 3;
  std::vector<double> e(frames, 0.0);
  std::vector<double> speeds(points, 0.0);
  for (std::size_t t = 1; t < frames; ++t) {
    for (std::size_t j = 0; j < points; ++j) {
      speeds[j] = distance(positions.data() + t * stride + j * 3, positions.data() + (t - 1) * stride + j * 3);
    }
    e[t] = 0.0 + numpy_sum(speeds.data(), points);
  }
  return e;
}

std::vector<double> bailando_speed(std::span<const double> positions, std::size_t frames,
                                   std::size_t points) {
  check_sizes(positions, frames, points);
  if (frames < 2 || points == 0) return {};
  const std::size_t stride = points * 3;
  std::vector<double> v(frames - 1, 0.0);
  std::vector<double> speeds(points, 0.0);
  for (std::size_t t = 0; t + 1 < frames; ++t) {
    for (std::size_t j = 0; j < points; ++j) {
      speeds[j] = distance(positions.data() + (t + 1) * stride + j * 3, positions.data() + t * stride + j * 3);
    }
    v[t] = (0.0 + numpy_sum(speeds.data(), points)) / static_cast<double>(points);
  }
  return v;
}

std::vector<double> gaussian_filter1d(std::span<const double> x, double sigma, double truncate) {
  if (!(sigma > 0.0) || !(truncate > 0.0) || !std::isfinite(sigma) || !std::isfinite(truncate)) {
    throw OptionError("sigma, truncate: must be positive and finite");
  }
  // int(truncate * sigma + 0.5), as SciPy: the radius 20 for σ 5, truncate 4.
  const auto radius = static_cast<std::ptrdiff_t>(std::floor(truncate * sigma + 0.5));
  // SciPy's _gaussian_kernel1d: exp(−0.5 / σ² · j²) over j = −radius … radius, divided by its
  // (NumPy-order) sum.
  std::vector<double> w(static_cast<std::size_t>(2 * radius + 1), 0.0);
  for (std::ptrdiff_t j = -radius; j <= radius; ++j) {
    const auto j2 = static_cast<double>(j * j);
    w[static_cast<std::size_t>(j + radius)] = std::exp(-0.5 / (sigma * sigma) * j2);
  }
  const double total = 0.0 + numpy_sum(w.data(), w.size());
  for (double& v : w) v /= total;
  const auto n = static_cast<std::ptrdiff_t>(x.size());
  std::vector<double> y(x.size(), 0.0);
  if (n == 0) return y;
  auto at = [&](std::ptrdiff_t i) {
    const std::ptrdiff_t period = 2 * n;
    std::ptrdiff_t p = i % period;
    if (p < 0) p += period;
    if (p >= n) p = period - 1 - p;
    return x[static_cast<std::size_t>(p)];
  };
  // SciPy's correlate1d for a symmetric filter (ni_filters.c): x[i] w₀, then the pairs
  // (x[i − d] + x[i + d]) w_d from the farthest in.
  const double* wc = w.data() + radius;
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    double s = at(i) * wc[0];
    for (std::ptrdiff_t d = radius; d >= 1; --d) s += (at(i - d) + at(i + d)) * wc[d];
    y[static_cast<std::size_t>(i)] = s;
  }
  return y;
}

std::vector<std::size_t> strict_minima(std::span<const double> x, std::size_t order) {
  if (order == 0) throw OptionError("order: must be at least 1");
  std::vector<std::size_t> out;
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    bool minimum = true;
    for (std::size_t s = 1; s <= order && minimum; ++s) {
      const std::size_t plus = std::min(i + s, n - 1);
      const std::size_t minus = i >= s ? i - s : 0;
      minimum = x[i] < x[plus] && x[i] < x[minus];
    }
    if (minimum) out.push_back(i);
  }
  return out;
}

std::vector<std::size_t> beat_frames(std::span<const double> beats_s, double rate_hz,
                                     std::size_t limit) {
  std::vector<std::size_t> out;
  for (double b : beats_s) {
    const double k = std::round(b * rate_hz);
    if (std::isfinite(k) && k >= 0.0 && k < static_cast<double>(limit)) {
      out.push_back(static_cast<std::size_t>(k));
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::optional<double> fact_score(std::span<const std::size_t> motion_beats,
                                 std::span<const std::size_t> music_beats) {
  if (motion_beats.empty()) return 0.0;
  if (music_beats.empty()) return std::nullopt;
  double sum = 0.0;
  for (std::size_t m : motion_beats) {
    const auto d2 = static_cast<double>(nearest_squared(m, music_beats));
    sum += std::exp(-d2 / (2.0 * kFactSigmaFrames * kFactSigmaFrames));
  }
  return sum / static_cast<double>(motion_beats.size());
}

std::optional<double> bailando_score(std::span<const std::size_t> music_beats,
                                     std::span<const std::size_t> motion_beats) {
  if (music_beats.empty() || motion_beats.empty()) return std::nullopt;
  double sum = 0.0;
  for (std::size_t b : music_beats) {
    const auto d2 = static_cast<double>(nearest_squared(b, motion_beats));
    sum += std::exp(-d2 / kBailandoTwoSigma2);
  }
  return sum / static_cast<double>(music_beats.size());
}

Alignment beat_align(std::span<const double> positions_m, std::size_t frames, std::size_t points,
                     double rate_hz, std::span<const double> beats_s, const Options& options) {
  options.validate();
  if (!(rate_hz > 0.0 && rate_hz <= motion::kMaxFrameRateHz)) {
    std::ostringstream ss;
    ss << "rate_hz: must be in (0, " << motion::kMaxFrameRateHz << "] Hz, got " << rate_hz;
    throw OptionError(ss.str());
  }
  for (double b : beats_s) {
    if (!std::isfinite(b)) throw OptionError("beats_s: every beat time must be finite");
  }
  check_sizes(positions_m, frames, points);
  if (frames == 0 || points == 0) {
    throw InputError("positions: no frame or no point to score");
  }
  Alignment a;
  a.motion_rate_hz = rate_hz;
  a.points = points;
  a.resampled = options.rate_hz > 0.0;
  a.rate_hz = a.resampled ? options.rate_hz : rate_hz;

  std::vector<double> p(positions_m.begin(), positions_m.end());
  a.filled_samples = fill_non_finite(p, frames, points);
  if (a.filled_samples > 0) {
    std::ostringstream ss;
    ss << a.filled_samples << " missing samples filled linearly between their point's own samples "
       << "before scoring (the references have no gaps)";
    a.warnings.push_back(ss.str());
  }
  if (a.resampled) {
    p = resample_cubic(p, frames, points, rate_hz, a.rate_hz);
    a.frames = p.size() / (points * 3);
  } else {
    a.frames = frames;
  }
  const std::size_t T = a.frames;

  for (double b : beats_s) {
    const double k = std::round(b * a.rate_hz);
    if (k >= 0.0 && k < static_cast<double>(T)) a.beats_s.push_back(b);
  }
  std::sort(a.beats_s.begin(), a.beats_s.end());

  // FACT.
  a.fact.curve_frames = T;
  a.fact.motion_beats = strict_minima(fact_envelope(p, T, points), kFactOrder);
  a.fact.music_beats = beat_frames(beats_s, a.rate_hz, T);
  a.fact.score = fact_score(a.fact.motion_beats, a.fact.music_beats);
  if (!a.fact.score) {
    a.warnings.push_back("bas_fact: undefined: motion beats but no music beat on the motion's frames "
                         "(the reference fails: the nearest of no beat)");
  }

  // Bailando.
  a.bailando.curve_frames = T >= 1 ? T - 1 : 0;
  const std::vector<double> speed = bailando_speed(p, T, points);
  a.bailando.motion_beats =
      strict_minima(gaussian_filter1d(speed, kBailandoSmoothSigmaFrames, kBailandoTruncate), 1);
  a.bailando.music_beats = beat_frames(beats_s, a.rate_hz, a.bailando.curve_frames);
  a.bailando.score = bailando_score(a.bailando.music_beats, a.bailando.motion_beats);
  if (!a.bailando.score) {
    a.warnings.push_back(a.bailando.music_beats.empty()
                             ? "bas_bailando: undefined: no music beat on the motion's frames below "
                               "T − 1 (the reference divides by zero)"
                             : "bas_bailando: undefined: no motion beat (the reference fails: the "
                               "nearest of no motion beat)");
  }
  if (a.fact.motion_beats.empty()) {
    a.warnings.push_back("bas_fact: 0: no motion beat (no strict minimum of the speed envelope over "
                         "±10 frames)");
  }
  return a;
}

Alignment beat_align(const motion::Clip& clip, std::span<const double> beats_s, const Options& options) {
  return beat_align(clip.positions_m(), clip.frames(), clip.markers(), clip.rate_hz(), beats_s, options);
}

std::optional<double> beat_align_score(std::span<const double> positions_m, std::size_t frames,
                                       std::size_t points, double rate_hz,
                                       std::span<const double> beats_s, Variant variant,
                                       const Options& options) {
  const Alignment a = beat_align(positions_m, frames, points, rate_hz, beats_s, options);
  return variant == Variant::fact ? a.fact.score : a.bailando.score;
}

CandidateShare candidate_share(const keypose::Result& keyposes,
                               std::span<const pause::Candidate> candidates) {
  CandidateShare s;
  double total = 0.0;
  for (const keypose::Keypose& k : keyposes.keyposes) {
    if (k.candidates.empty()) continue;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    for (std::size_t i : k.candidates) {
      if (i >= candidates.size()) throw std::out_of_range("candidate_share: candidate index past the list");
      const std::size_t f = candidates[i].frame;
      best = std::min(best, f > k.frame ? f - k.frame : k.frame - f);
    }
    ++s.keyposes;
    if (best <= 1) ++s.within_1_frame;
    total += static_cast<double>(best);
  }
  if (s.keyposes > 0) {
    s.share = static_cast<double>(s.within_1_frame) / static_cast<double>(s.keyposes);
    s.mean_abs_offset_frames = total / static_cast<double>(s.keyposes);
  }
  return s;
}

}  // namespace keypose::score
