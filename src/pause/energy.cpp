#include "keypose/pause/energy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include "core/simd_internal.hpp"
#include "core/sum_internal.hpp"
#include "core/text_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::pause {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::size_t frames_for(double seconds, double rate_hz) {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(seconds * rate_hz)));
}

// L coordinates of one frame's derivative from c on, held in L accumulators across the taps (the
// compiler keeps them in registers: L / 4 independent AVX chains, L / 8 AVX-512 ones).
template <std::size_t L>
[[gnu::always_inline]] inline void velocity_slice(const double* p, std::size_t width, std::size_t t,
                                                  std::size_t h, double scale, std::size_t c,
                                                  double* out) {
  double a[L] = {};
  double kk = 0.0;
  for (std::size_t k = 1; k <= h; ++k) {
    const double* ahead = p + (t + k) * width + c;
    const double* behind = p + (t - k) * width + c;
    kk += 1.0;  // = k, exactly
    for (std::size_t j = 0; j < L; ++j) a[j] += kk * (ahead[j] - behind[j]);
  }
  for (std::size_t j = 0; j < L; ++j) out[c + j] = a[j] * scale;
}

// The Savitzky–Golay derivative of one frame, t in [h, frames − h): out = scale · Σ_{k=1..h}
// k (x(t+k) − x(t−k)) over the `width` coordinates of a row (the centre tap has weight 0).
// Thirty-two coordinates at a time, then sixteen, four, one: a sum over the taps is a chain of
// dependent adds, and enough chains side by side keep the adder busy. Every coordinate's sum runs
// over k in the same order whatever its slice: the same numbers. Built for AVX-512, AVX2 and any
// x86-64 (src/core/simd_internal.hpp).
KEYPOSE_HOT_LOOP void velocity_row(const double* p, std::size_t width, std::size_t t, std::size_t h,
                                   double scale, double* out) {
  std::size_t c = 0;
  for (; c + 32 <= width; c += 32) velocity_slice<32>(p, width, t, h, scale, c, out);
  for (; c + 16 <= width; c += 16) velocity_slice<16>(p, width, t, h, scale, c, out);
  for (; c + 4 <= width; c += 4) velocity_slice<4>(p, width, t, h, scale, c, out);
  for (; c < width; ++c) velocity_slice<1>(p, width, t, h, scale, c, out);
}

// Frames whose differentiation window [t − h, t + h] lies in the clip and holds only valid
// frames: the frames velocity_row may be asked for.
std::vector<std::uint8_t> differentiable(const motion::Clip& clip, std::size_t h) {
  const std::size_t frames = clip.frames();
  std::vector<std::uint8_t> ok(frames, 0);
  if (h > frames / 2) return ok;  // 2h + 1 > frames
  std::vector<std::size_t> invalid_prefix(frames + 1, 0);
  for (std::size_t f = 0; f < frames; ++f) {
    invalid_prefix[f + 1] = invalid_prefix[f] + (clip.valid(f) ? 0 : 1);
  }
  for (std::size_t t = h; t + h < frames; ++t) {
    ok[t] = invalid_prefix[t + h + 1] - invalid_prefix[t - h] == 0 ? 1 : 0;
  }
  return ok;
}

// |v_i| and |v_i − v_c| of every marker of a frame: squares first, then the roots in a loop of
// their own (it vectorises).
KEYPOSE_HOT_LOOP void speeds(const double* v, const double* vc, std::size_t markers, double* speed,
                             double* speed_local) {
  for (std::size_t i = 0; i < markers; ++i) {
    const double* vi = v + i * 3;
    speed[i] = vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2];
    const double d0 = vi[0] - vc[0], d1 = vi[1] - vc[1], d2 = vi[2] - vc[2];
    speed_local[i] = d0 * d0 + d1 * d1 + d2 * d2;
  }
  for (std::size_t i = 0; i < markers; ++i) speed[i] = std::sqrt(speed[i]);
  for (std::size_t i = 0; i < markers; ++i) speed_local[i] = std::sqrt(speed_local[i]);
}

// Σ w_i x_i in four interleaved parts (core/sum_internal.hpp).
double weighted_sum(const double* w, const double* x, std::size_t count) {
  return ::keypose::detail::sum_in_fours(count, [w, x](std::size_t i) { return w[i] * x[i]; });
}

double sg_scale(double rate_hz, std::size_t h) {
  double denom = 0.0;
  for (std::size_t k = 1; k <= h; ++k) denom += 2.0 * static_cast<double>(k * k);
  return rate_hz / denom;
}
}  // namespace

const char* to_string(EnergyForm form) noexcept {
  return form == EnergyForm::speed_sum ? "speed_sum" : "vector_sum";
}

const char* to_string(ThresholdMode mode) noexcept {
  return mode == ThresholdMode::relative ? "relative" : "absolute";
}

const char* to_string(Source source) noexcept {
  switch (source) {
    case Source::global: return "global";
    case Source::local: return "local";
    case Source::both: return "both";
  }
  return "?";
}

void Options::validate(std::size_t markers) const {
  auto range = [](const char* name, double v, double lo, double hi, bool lo_open) {
    const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
    if (!ok) {
      std::ostringstream ss;
      ss << name << ": must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "], got " << v;
      throw OptionError(ss.str());
    }
  };
  range("velocity_window_s", velocity_window_s, 0.0, 2.0, false);
  range("threshold_quantile", threshold_quantile, 0.0, 1.0, true);
  range("threshold_m_s", threshold_m_s, 0.0, 1e3, true);
  range("minimum_half_window_s", minimum_half_window_s, 0.0, 1.0, false);
  if (!weights.empty()) {
    if (weights.size() != markers) {
      throw OptionError("weights: " + std::to_string(weights.size()) + " weights given for " +
                        std::to_string(markers) + " markers");
    }
    double sum = 0.0;
    for (double w : weights) {
      if (!std::isfinite(w) || w < 0.0) throw OptionError("weights: each weight must be ≥ 0 and finite");
      sum += w;
    }
    if (!(sum > 0.0)) throw OptionError("weights: at least one weight must be > 0");
  }
}

std::vector<double> marker_velocities(const motion::Clip& clip, std::size_t h) {
  const std::size_t width = clip.markers() * 3;
  std::vector<double> v(clip.frames() * width, kNaN);
  if (h == 0) h = 1;
  if (h > clip.frames() / 2) return v;  // 2h + 1 > frames: no window fits in the clip
  const std::vector<std::uint8_t> ok = differentiable(clip, h);
  const double scale = sg_scale(clip.rate_hz(), h);
  for (std::size_t t = 0; t < ok.size(); ++t) {
    if (ok[t] != 0) velocity_row(clip.positions_m().data(), width, t, h, scale, v.data() + t * width);
  }
  return v;
}

double quantile(std::vector<double> values, double q) {
  if (!(q >= 0.0 && q <= 1.0)) {
    throw OptionError("quantile: q must be in [0, 1], got " + ::keypose::detail::to_text(q));
  }
  std::erase_if(values, [](double x) { return !std::isfinite(x); });
  if (values.empty()) return kNaN;
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const double frac = pos - static_cast<double>(lo);
  // The lo-th smallest by selection, then the (lo+1)-th: the smallest of what lies above it.
  const auto at = values.begin() + static_cast<std::ptrdiff_t>(lo);
  std::nth_element(values.begin(), at, values.end());
  const double below = *at;
  const double above = lo + 1 < values.size() ? *std::min_element(at + 1, values.end()) : below;
  return below + frac * (above - below);
}

std::vector<std::size_t> local_minima(const std::vector<double>& values, std::size_t h,
                                      double threshold) {
  std::vector<std::size_t> minima;
  if (h == 0) h = 1;
  const std::size_t n = values.size();
  if (h > n / 2) return minima;  // 2h + 1 > n (without overflowing 2h + 1)
  for (std::size_t t = h; t + h < n; ++t) {
    const double x = values[t];
    if (!std::isfinite(x) || !(x <= threshold)) continue;
    bool is_min = true;
    for (std::size_t s = t - h; s <= t + h && is_min; ++s) {
      if (s == t) continue;
      const double y = values[s];
      const bool below = s < t ? x < y : x <= y;  // strictly below the earlier side
      is_min = std::isfinite(y) && below;
    }
    if (is_min) minima.push_back(t);
  }
  return minima;
}

Result find_pauses(const motion::Clip& clip, const Options& options) {
  options.validate(clip.markers());
  Result r;
  const std::size_t frames = clip.frames();
  const std::size_t markers = clip.markers();
  // Window lengths in frames follow the capture's nominal rate: a clock correction of a percent
  // (a dance folder's span, the sync) must not change which frames a window spans — at 25 Hz,
  // 0.1 s is 2.5 frames, and 24.84 Hz would round it to 2 instead of 3.
  const double frame_rate = clip.time_base().nominal_rate_hz > 0.0 ? clip.time_base().nominal_rate_hz
                                                                   : clip.rate_hz();
  r.velocity_half_window_frames = frames_for(options.velocity_window_s / 2.0, frame_rate);
  r.minimum_half_window_frames = frames_for(options.minimum_half_window_s, frame_rate);

  std::vector<double> w = options.weights;
  if (w.empty()) w.assign(markers, 1.0);
  double wsum = 0.0;
  for (double x : w) wsum += x;
  for (double& x : w) x /= wsum;

  // Body-centre velocity is the mean of the centre markers' velocities (the derivative is linear).
  // One frame's velocities at a time: the energies need no more (a long capture's velocities
  // would be as large as its positions).
  const std::size_t h = r.velocity_half_window_frames;
  const std::vector<std::uint8_t> ok = differentiable(clip, h);
  const double scale = sg_scale(clip.rate_hz(), h);
  std::vector<double> row(markers * 3), speed(markers), speed_local(markers);
  const double* vt = row.data();
  const auto& centre = clip.centre_markers();
  r.energy_global_m_s.assign(frames, kNaN);
  r.energy_local_m_s.assign(frames, kNaN);
  for (std::size_t t = 0; t < frames; ++t) {
    if (ok[t] == 0) continue;
    velocity_row(clip.positions_m().data(), markers * 3, t, h, scale, row.data());
    double vc[3] = {0.0, 0.0, 0.0};
    for (std::size_t m : centre) {
      for (std::size_t k = 0; k < 3; ++k) vc[k] += vt[m * 3 + k];
    }
    for (double& x : vc) x /= static_cast<double>(centre.size());
    double eg = 0.0, el = 0.0;
    if (options.form == EnergyForm::speed_sum) {
      speeds(vt, vc, markers, speed.data(), speed_local.data());
      eg = weighted_sum(w.data(), speed.data(), markers);
      el = weighted_sum(w.data(), speed_local.data(), markers);
    } else {
      double sg[3] = {0.0, 0.0, 0.0}, sl[3] = {0.0, 0.0, 0.0};
      for (std::size_t i = 0; i < markers; ++i) {
        for (std::size_t k = 0; k < 3; ++k) {
          sg[k] += w[i] * vt[i * 3 + k];
          sl[k] += w[i] * (vt[i * 3 + k] - vc[k]);
        }
      }
      eg = std::sqrt(sg[0] * sg[0] + sg[1] * sg[1] + sg[2] * sg[2]);
      el = std::sqrt(sl[0] * sl[0] + sl[1] * sl[1] + sl[2] * sl[2]);
    }
    r.energy_global_m_s[t] = eg;
    r.energy_local_m_s[t] = el;
  }

  if (options.threshold_mode == ThresholdMode::relative) {
    r.threshold_global_m_s = quantile(r.energy_global_m_s, options.threshold_quantile);
    r.threshold_local_m_s = quantile(r.energy_local_m_s, options.threshold_quantile);
  } else {
    r.threshold_global_m_s = options.threshold_m_s;
    r.threshold_local_m_s = options.threshold_m_s;
  }
  if (std::isnan(r.threshold_global_m_s)) {
    r.warnings.emplace_back(
        "no frame has a defined energy (too few valid frames for the differentiation window): no "
        "pause candidates");
    return r;
  }

  const auto mg = local_minima(r.energy_global_m_s, r.minimum_half_window_frames, r.threshold_global_m_s);
  const auto ml = local_minima(r.energy_local_m_s, r.minimum_half_window_frames, r.threshold_local_m_s);
  r.minima_global = mg.size();
  r.minima_local = ml.size();
  std::vector<unsigned> fired(frames, 0);
  for (std::size_t t : mg) fired[t] |= static_cast<unsigned>(Source::global);
  for (std::size_t t : ml) fired[t] |= static_cast<unsigned>(Source::local);
  for (std::size_t t = 0; t < frames; ++t) {
    if (fired[t] == 0) continue;
    r.candidates.push_back(Candidate{t, clip.time_s(t), static_cast<Source>(fired[t]),
                                     r.energy_global_m_s[t], r.energy_local_m_s[t]});
  }
  return r;
}

}  // namespace keypose::pause
