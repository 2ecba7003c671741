#include "keypose/pause/energy.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "keypose/error.hpp"

namespace keypose::pause {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::size_t frames_for(double seconds, double rate_hz) {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(seconds * rate_hz)));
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
  const std::size_t frames = clip.frames();
  const std::size_t width = clip.markers() * 3;
  std::vector<double> v(frames * width, kNaN);
  if (h == 0) h = 1;
  if (frames < 2 * h + 1) return v;
  double denom = 0.0;
  for (std::size_t k = 1; k <= h; ++k) denom += 2.0 * static_cast<double>(k * k);
  const double scale = clip.rate_hz() / denom;
  const auto p = clip.positions_m();
  // Frames whose window touches an invalid frame stay NaN: count invalid frames in the window.
  std::vector<std::size_t> invalid_prefix(frames + 1, 0);
  for (std::size_t f = 0; f < frames; ++f) {
    invalid_prefix[f + 1] = invalid_prefix[f] + (clip.valid(f) ? 0 : 1);
  }
  for (std::size_t t = h; t + h < frames; ++t) {
    if (invalid_prefix[t + h + 1] - invalid_prefix[t - h] != 0) continue;
    double* out = v.data() + t * width;
    std::fill(out, out + width, 0.0);
    for (std::size_t k = 1; k <= h; ++k) {
      const double* ahead = p.data() + (t + k) * width;
      const double* behind = p.data() + (t - k) * width;
      const double kk = static_cast<double>(k);
      for (std::size_t c = 0; c < width; ++c) out[c] += kk * (ahead[c] - behind[c]);
    }
    for (std::size_t c = 0; c < width; ++c) out[c] *= scale;
  }
  return v;
}

double quantile(std::vector<double> values, double q) {
  std::erase_if(values, [](double x) { return !std::isfinite(x); });
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] + frac * (values[hi] - values[lo]);
}

std::vector<std::size_t> local_minima(const std::vector<double>& values, std::size_t h,
                                      double threshold) {
  std::vector<std::size_t> minima;
  if (h == 0) h = 1;
  const std::size_t n = values.size();
  if (n < 2 * h + 1) return minima;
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
  r.velocity_half_window_frames = frames_for(options.velocity_window_s / 2.0, clip.rate_hz());
  r.minimum_half_window_frames = frames_for(options.minimum_half_window_s, clip.rate_hz());

  std::vector<double> w = options.weights;
  if (w.empty()) w.assign(markers, 1.0);
  double wsum = 0.0;
  for (double x : w) wsum += x;
  for (double& x : w) x /= wsum;

  // Body-centre velocity is the mean of the centre markers' velocities (the derivative is linear).
  const std::vector<double> v = marker_velocities(clip, r.velocity_half_window_frames);
  const auto& centre = clip.centre_markers();
  r.energy_global_m_s.assign(frames, kNaN);
  r.energy_local_m_s.assign(frames, kNaN);
  for (std::size_t t = 0; t < frames; ++t) {
    const double* vt = v.data() + t * markers * 3;
    if (std::isnan(vt[0])) continue;
    double vc[3] = {0.0, 0.0, 0.0};
    for (std::size_t m : centre) {
      for (std::size_t k = 0; k < 3; ++k) vc[k] += vt[m * 3 + k];
    }
    for (double& x : vc) x /= static_cast<double>(centre.size());
    double eg = 0.0, el = 0.0;
    if (options.form == EnergyForm::speed_sum) {
      for (std::size_t i = 0; i < markers; ++i) {
        const double* vi = vt + i * 3;
        eg += w[i] * std::sqrt(vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2]);
        const double d0 = vi[0] - vc[0], d1 = vi[1] - vc[1], d2 = vi[2] - vc[2];
        el += w[i] * std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
      }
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
