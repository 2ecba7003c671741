#include "keypose/sync/sync.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <tuple>

#include "core/text_internal.hpp"
#include "keypose/error.hpp"
#include "sync/lock_internal.hpp"

namespace keypose::sync {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// The motion energy is scanned at most at about this rate (MotionSignal::energy).
constexpr double kSignalRateHz = 25.0;
/// Fewer pauses than this give no estimate from the pauses.
constexpr std::size_t kMinCandidates = 8;
/// A cycle counts when it has at least this share of the frames its span holds (and 3).
constexpr double kMinCycleCoverage = 0.75;
/// The ratio grid's step: the phase of the last cycle moves by a tenth of a cycle per step.
constexpr double kStepCycles = 0.1;
/// The energy's grid is coarser: its lock falls off over half a cycle of drift (its peak is as
/// wide as the whole take's phase moving by a cycle); half a beat's drift per step puts a grid
/// point within a quarter of a beat's of the peak (and every bar length is sampled more finely),
/// and the golden section over ± one step finds the top.
constexpr double kEnergyStepCycles = 0.5;
/// The longest ratio grid (an hour-long take at ±10 %: steps are then coarser).
constexpr std::size_t kMaxGridSteps = 20001;
/// Golden-section iterations of the refinement (the bracket shrinks by 0.618 each).
constexpr int kRefineIterations = 24;

using detail::energy_lock;
using detail::p_text;
using detail::Grid;

double wrap_half(double x) { return x - std::floor(x + 0.5); }  // into [−½, ½)

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double median_period(std::span<const double> beats) {
  std::vector<double> d;
  for (std::size_t i = 1; i < beats.size(); ++i) d.push_back(beats[i] - beats[i - 1]);
  return median(std::move(d));
}

/// Phases of the candidates around their nearest beat (cycles, [−½, ½)); `times` ascending.
std::vector<double> pause_phases(std::span<const double> times, const Grid& grid,
                                 const Alignment& a, int beats_per_cycle = 1, double t_lo = -std::numeric_limits<double>::infinity(),
                                 double t_hi = std::numeric_limits<double>::infinity()) {
  std::vector<double> out;
  out.reserve(times.size());
  std::size_t cursor = 0;
  const auto per = static_cast<double>(beats_per_cycle);
  for (double t : times) {
    if (t < t_lo || t >= t_hi) continue;
    const double u = grid.index(a.song_time_s(t), cursor);
    if (std::isfinite(u)) out.push_back(wrap_half(u / per));
  }
  return out;
}

/// |mean of e^{2πiφ}| of the candidates at `a` (no allocation: the scan's inner loop).
double pause_resultant(std::span<const double> times, const Grid& grid, const Alignment& a,
                       std::size_t* count = nullptr) {
  double c = 0.0, s = 0.0;
  std::size_t n = 0;
  std::size_t cursor = 0;
  for (double t : times) {
    const double u = grid.index(a.song_time_s(t), cursor);
    if (!std::isfinite(u)) continue;
    c += std::cos(kTwoPi * u);
    s += std::sin(kTwoPi * u);
    ++n;
  }
  if (count) *count = n;
  return n > 0 ? std::hypot(c, s) / static_cast<double>(n) : 0.0;
}

/// Refines the maximum of f(ratio) by golden section over [centre − h, centre + h] (within
/// 1 ± drift), where `centre` is the best point of a grid of step h. Returns {ratio, value,
/// at_bound}: the grid point when the bracket's interior is lower; at_bound when the result lies
/// within half a step of 1 ± drift.
template <class F>
std::tuple<double, double, bool> refine_ratio(F&& f, double centre, double h, double drift) {
  const double lo = 1.0 - drift;
  const double hi = 1.0 + drift;
  const double centre_value = f(centre);
  if (!(h > 0.0)) return {centre, centre_value, false};
  double a = std::max(lo, centre - h);
  double b = std::min(hi, centre + h);
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = b - g * (b - a);
  double x2 = a + g * (b - a);
  double f1 = f(x1);
  double f2 = f(x2);
  for (int it = 0; it < kRefineIterations; ++it) {
    if (f1 >= f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = f(x2);
    }
  }
  double ratio = f1 >= f2 ? x1 : x2;
  double value = std::max(f1, f2);
  if (centre_value > value) {
    ratio = centre;
    value = centre_value;
  }
  const bool at_bound = ratio <= lo + 0.5 * h || ratio >= hi - 0.5 * h;
  return {ratio, value, at_bound};
}

/// Maximises f(ratio) over [1 − drift, 1 + drift] on a grid of `step`, then by golden section
/// around the best grid point (refine_ratio). Returns {ratio, value, at_bound}.
template <class F>
std::tuple<double, double, bool> maximise_ratio(F&& f, double drift, double step) {
  if (!(drift > 0.0)) return {1.0, f(1.0), false};
  const double lo = 1.0 - drift;
  auto steps = static_cast<std::size_t>(std::ceil(2.0 * drift / step));
  steps = std::clamp<std::size_t>(steps, 2, kMaxGridSteps - 1);
  const double h = 2.0 * drift / static_cast<double>(steps);
  std::size_t best = 0;
  double best_value = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i <= steps; ++i) {
    const double value = f(lo + h * static_cast<double>(i));
    if (value > best_value) {
      best_value = value;
      best = i;
    }
  }
  return refine_ratio(f, lo + h * static_cast<double>(best), h, drift);
}

struct Trend {
  double slope = 0.0;      ///< cycles per second
  double intercept = 0.0;  ///< cycles at t = 0
  double slope_se = kNaN;
  double intercept_se = kNaN;
};

/// Weighted least-squares line through (t, phase) after unwrapping the phases in time order.
Trend phase_trend(std::vector<std::array<double, 3>> points) {  // {t, phase, weight}
  Trend tr;
  std::erase_if(points, [](const auto& p) { return !(p[2] > 0.0) || !std::isfinite(p[1]); });
  if (points.size() < 3) return tr;
  for (std::size_t i = 1; i < points.size(); ++i) {
    points[i][1] = points[i - 1][1] + wrap_half(points[i][1] - points[i - 1][1]);
  }
  double sw = 0.0, st = 0.0, sp = 0.0;
  for (const auto& p : points) {
    sw += p[2];
    st += p[2] * p[0];
    sp += p[2] * p[1];
  }
  const double tm = st / sw;
  const double pm = sp / sw;
  double stt = 0.0, stp = 0.0;
  for (const auto& p : points) {
    stt += p[2] * (p[0] - tm) * (p[0] - tm);
    stp += p[2] * (p[0] - tm) * (p[1] - pm);
  }
  if (!(stt > 0.0)) return tr;
  tr.slope = stp / stt;
  tr.intercept = pm - tr.slope * tm;
  double rss = 0.0;
  for (const auto& p : points) {
    const double r = p[1] - (tr.intercept + tr.slope * p[0]);
    rss += p[2] * r * r;
  }
  const double sigma2 = rss / static_cast<double>(points.size() - 2) /
                        (sw / static_cast<double>(points.size()));
  const double w_mean = sw / static_cast<double>(points.size());
  tr.slope_se = std::sqrt(sigma2 / (stt / w_mean));
  tr.intercept_se = std::sqrt(sigma2 * (1.0 / static_cast<double>(points.size()) +
                                        tm * tm / (stt / w_mean)));
  return tr;
}

double duration_of(const MotionSignal& m) {
  return m.energy.size() > 1 && m.rate_hz > 0.0 ? static_cast<double>(m.energy.size() - 1) / m.rate_hz
                                               : 0.0;
}

std::string ms(double s) {
  std::ostringstream ss;
  ss.setf(std::ios::fixed);
  ss.precision(0);
  ss << (s * 1000.0 >= 0.0 ? "+" : "") << s * 1000.0 << " ms";
  return ss.str();
}

std::string ppm(double ratio) {
  std::ostringstream ss;
  ss.setf(std::ios::fixed);
  ss.precision(0);
  const double v = (ratio - 1.0) * 1e6;
  ss << (v >= 0.0 ? "+" : "") << v << " ppm";
  return ss.str();
}


}  // namespace

namespace detail {

/// cos x and sin x of a frame's phase step: by their Taylor series to x⁷ when |x| < 1 (an error
/// below 3·10⁻⁵, applied over the few frames of one beat), else by the library.
inline void rotation(double x, double& c, double& s) noexcept {
  if (std::abs(x) < 1.0) {
    const double x2 = x * x;
    c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
    s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)));
  } else {
    c = std::cos(x);
    s = std::sin(x);
  }
}

/// The energy locks at cycles of 1 … kCycles beats over motion times [t_lo, t_hi), in one pass
/// over the frames (the beat phase is computed once per frame for every cycle length).
std::array<Lock, kCycles> energy_locks(const MotionSignal& m, const Grid& grid, const Alignment& a,
                                       double t_lo, double t_hi) {
  std::array<Lock, kCycles> locks;
  for (std::size_t c = 0; c < kCycles; ++c) locks[c].beats_per_cycle = static_cast<int>(c + 1);
  if (m.rate_hz <= 0.0 || grid.size() < 2) return locks;
  struct Cycle {
    std::complex<double> total = 0.0;
    double amplitude = 0.0, amplitude2 = 0.0;
    long index = std::numeric_limits<long>::min();
    double sx = 0.0, sxc = 0.0, sxs = 0.0, sc = 0.0, ss = 0.0;
    std::size_t n = 0;
    double cs = 1.0, sn = 0.0, rc = 1.0, rs = 0.0;  // e^{2πiφ} now, and its step per frame
  };
  std::array<Cycle, kCycles> cy;
  const auto finish = [&](std::size_t c) {
    Cycle& k = cy[c];
    if (k.n == 0) return;
    const auto per = static_cast<double>(c + 1);
    // Frames the cycle's span holds on the motion's clock.
    const double first = grid.time_of(static_cast<double>(k.index) * per);
    const double last = grid.time_of(static_cast<double>(k.index + 1) * per);
    const double expected = (last - first) * a.rate_ratio * m.rate_hz;
    if (std::isfinite(expected) && static_cast<double>(k.n) >= std::max(3.0, kMinCycleCoverage * expected)) {
      const double mean = k.sx / static_cast<double>(k.n);
      const std::complex<double> z(k.sxc - mean * k.sc, -(k.sxs - mean * k.ss));
      k.total += z;
      const double r = std::abs(z);
      k.amplitude += r;
      k.amplitude2 += r * r;
      ++locks[c].cycles;
    }
    k.sx = k.sxc = k.sxs = k.sc = k.ss = 0.0;
    k.n = 0;
  };
  std::size_t cursor = 0;
  const std::size_t first_frame =
      t_lo > 0.0 ? static_cast<std::size_t>(std::ceil(t_lo * m.rate_hz - 1e-9)) : 0;
  // Within one beat interval the phase grows linearly from frame to frame: e^{2πiφ} is rotated
  // by a fixed step there, and computed afresh at each new interval (or after a skipped frame).
  const double song_per_frame = 1.0 / (m.rate_hz * a.rate_ratio);
  std::size_t last_f = std::numeric_limits<std::size_t>::max();
  std::size_t last_k = std::numeric_limits<std::size_t>::max();
  for (std::size_t f = first_frame; f < m.energy.size(); ++f) {
    const double t = static_cast<double>(f) / m.rate_hz;
    if (t >= t_hi) break;
    const double x = m.energy[f];
    if (!std::isfinite(x)) continue;
    const double u = grid.index(a.song_time_s(t), cursor);
    if (!std::isfinite(u)) continue;
    const bool rotate = f == last_f + 1 && cursor == last_k;
    const double step = rotate ? 0.0 : kTwoPi * song_per_frame / grid.interval(cursor);
    for (std::size_t c = 0; c < kCycles; ++c) {
      Cycle& k = cy[c];
      const auto per = static_cast<double>(c + 1);
      const double v = u / per;
      const auto idx = static_cast<long>(std::floor(v));
      if (idx != k.index) {
        finish(c);
        k.index = idx;
      }
      if (rotate) {
        const double c1 = k.cs * k.rc - k.sn * k.rs;
        k.sn = k.sn * k.rc + k.cs * k.rs;
        k.cs = c1;
      } else {
        const double phi = kTwoPi * (v - static_cast<double>(idx));
        k.cs = std::cos(phi);
        k.sn = std::sin(phi);
        rotation(step / per, k.rc, k.rs);
      }
      k.sx += x;
      k.sxc += x * k.cs;
      k.sxs += x * k.sn;
      k.sc += k.cs;
      k.ss += k.sn;
      ++k.n;
    }
    last_f = f;
    last_k = cursor;
  }
  for (std::size_t c = 0; c < kCycles; ++c) {
    finish(c);
    Cycle& k = cy[c];
    Lock& lock = locks[c];
    if (k.amplitude > 0.0) {
      lock.lock = std::min(1.0, std::abs(k.total) / k.amplitude);
      lock.effective_cycles = k.amplitude * k.amplitude / k.amplitude2;
      lock.p_value = rayleigh_p(lock.effective_cycles, lock.lock);
      const double peak = -std::arg(k.total) / kTwoPi;
      lock.peak_phase = peak - std::floor(peak);
    }
  }
  return locks;
}

Lock energy_lock(const MotionSignal& m, const Grid& grid, const Alignment& a, int beats_per_cycle,
                 double t_lo, double t_hi) {
  assert(beats_per_cycle >= 1 && beats_per_cycle <= static_cast<int>(kCycles));
  return energy_locks(m, grid, a, t_lo, t_hi)[static_cast<std::size_t>(beats_per_cycle - 1)];
}

}  // namespace detail

const char* to_string(Mode mode) noexcept {
  switch (mode) {
    case Mode::automatic: return "auto";
    case Mode::off: return "off";
  }
  return "?";
}

Mode parse_mode(std::string_view text) {
  if (text == "auto") return Mode::automatic;
  if (text == "off") return Mode::off;
  throw OptionError("--sync: expected auto or off, got \"" + std::string(text) + "\"");
}

void Options::validate() const {
  const auto range = [](const char* name, double v, double lo, double hi, const char* unit) {
    if (!(v >= lo && v <= hi)) {
      std::ostringstream ss;
      ss << name << ": must be in [" << lo << ", " << hi << "]" << unit << ", got " << v;
      throw OptionError(ss.str());
    }
  };
  range("--sync-search-s", search_s, 0.0, 60.0, " s (0 = one beat)");
  range("--sync-max-drift", max_drift, 0.0, 0.1, " (a ratio: 0.03 is ±3 %)");
  range("sync window_s", window_s, 4.0, 600.0, " s");
  if (!(std::isfinite(keypose_window_s) && keypose_window_s > 0.0 && keypose_window_s <= 1.0)) {
    throw OptionError("sync keypose_window_s: must be in (0, 1] s");
  }
}

double rayleigh_p(double n, double resultant_length) {
  if (!(n >= 2.0) || !std::isfinite(resultant_length)) return 1.0;
  const double r = std::clamp(resultant_length, 0.0, 1.0) * n;
  const double p = std::exp(std::sqrt(1.0 + 4.0 * n + 4.0 * (n * n - r * r)) - (1.0 + 2.0 * n));
  return std::clamp(p, 0.0, 1.0);
}

PhaseStats phase_stats(std::span<const double> phases, std::size_t bins) {
  if (bins == 0) throw OptionError("phase_stats: bins must be ≥ 1");
  PhaseStats s;
  s.histogram.assign(bins, 0);
  double c = 0.0, sn = 0.0, c2 = 0.0, s2 = 0.0;
  for (double p : phases) {
    if (!std::isfinite(p)) continue;
    const double w = wrap_half(p);
    c += std::cos(kTwoPi * w);
    sn += std::sin(kTwoPi * w);
    c2 += std::cos(2.0 * kTwoPi * w);
    s2 += std::sin(2.0 * kTwoPi * w);
    const auto bin = std::min(bins - 1, static_cast<std::size_t>((w + 0.5) * static_cast<double>(bins)));
    ++s.histogram[bin];
    ++s.n;
  }
  if (s.n == 0) {
    s.mean_phase_se = kNaN;
    return s;
  }
  const auto n = static_cast<double>(s.n);
  s.resultant_length = std::min(1.0, std::hypot(c, sn) / n);
  s.rayleigh_p = rayleigh_p(n, s.resultant_length);
  s.mean_phase = s.resultant_length > 0.0 ? wrap_half(std::atan2(sn, c) / kTwoPi) : 0.0;
  // Fisher (1993), eq. 4.21: δ = (1 − ρ₂) / (2 ρ²), se = √(δ / n) radians; ρ₂ is the mean
  // resultant length of the doubled angles, taken about the mean direction.
  if (s.n < 2 || s.resultant_length <= 0.0) {
    s.mean_phase_se = kNaN;
  } else {
    const double mu = kTwoPi * s.mean_phase;
    const double rho2 = (c2 * std::cos(2.0 * mu) + s2 * std::sin(2.0 * mu)) / n;
    const double delta = (1.0 - rho2) / (2.0 * s.resultant_length * s.resultant_length);
    s.mean_phase_se = std::sqrt(std::max(0.0, delta) / n) / kTwoPi;
  }
  return s;
}

MotionSignal motion_signal(const motion::Clip& clip, const pause::Result& pauses) {
  MotionSignal m;
  // The energy at most kSignalRateHz: means of blocks of k frames (a block with an undefined
  // frame is undefined). The energy is already smooth over its 0.2-s differentiation window, and
  // the locks scan it hundreds of times (a 120-Hz take would cost five times as much for nothing).
  const auto k = std::max<std::size_t>(1, static_cast<std::size_t>(clip.rate_hz() / kSignalRateHz));
  m.rate_hz = clip.rate_hz() / static_cast<double>(k);
  m.energy.assign(clip.frames() / k, kNaN);
  for (std::size_t i = 0; i < m.energy.size(); ++i) {
    double sum = 0.0;
    for (std::size_t f = i * k; f < (i + 1) * k; ++f) {
      const double g = f < pauses.energy_global_m_s.size() ? pauses.energy_global_m_s[f] : kNaN;
      const double l = f < pauses.energy_local_m_s.size() ? pauses.energy_local_m_s[f] : kNaN;
      sum += clip.valid(f) ? g + l : kNaN;  // NaN when either is
    }
    m.energy[i] = sum / static_cast<double>(k);
  }
  for (const pause::Candidate& c : pauses.candidates) m.candidates_s.push_back(c.time_s);
  std::sort(m.candidates_s.begin(), m.candidates_s.end());
  return m;
}

Measure measure(const MotionSignal& motion, std::span<const double> beats_s,
                const Alignment& alignment, double window_s) {
  Measure out;
  out.alignment = alignment;
  const Grid grid(beats_s);
  out.beat_period_s = median_period(beats_s);
  const auto locks = detail::energy_locks(motion, grid, alignment);
  out.beat = locks[0];
  for (std::size_t m = 1; m < detail::kCycles; ++m) out.bars[m - 1] = locks[m];
  out.bar = *std::min_element(out.bars.begin(), out.bars.end(), [](const Lock& a, const Lock& b) {
    return a.p_value < b.p_value || (a.p_value == b.p_value && a.lock > b.lock);
  });
  const std::vector<double> beat_phases = pause_phases(motion.candidates_s, grid, alignment);
  out.pauses_beat = phase_stats(beat_phases, 20);
  const int per_bar = out.bar.beats_per_cycle;
  out.pauses_bar = phase_stats(pause_phases(motion.candidates_s, grid, alignment, per_bar),
                               10 * static_cast<std::size_t>(per_bar));
  out.lag_s = out.pauses_beat.n > 0 && std::isfinite(out.beat_period_s)
                  ? out.pauses_beat.mean_phase * out.beat_period_s
                  : kNaN;

  const double T = duration_of(motion);
  if (T > 0.0 && window_s > 0.0) {
    const double hop = window_s / 2.0;
    for (double start = 0.0; start < T; start += hop) {
      Window w;
      w.start_s = start;
      w.end_s = std::min(T, start + window_s);
      if (w.end_s - w.start_s < 0.5 * window_s && start > 0.0) break;  // a stub at the end
      const auto wl = detail::energy_locks(motion, grid, alignment, w.start_s, w.end_s);
      w.beat = wl[0];
      w.bar = wl[static_cast<std::size_t>(per_bar - 1)];
      const std::vector<double> ph =
          pause_phases(motion.candidates_s, grid, alignment, 1, w.start_s, w.end_s);
      const PhaseStats st = phase_stats(ph, 1);
      w.candidates = st.n;
      w.lag_s = st.n > 0 ? st.mean_phase * out.beat_period_s : kNaN;
      out.windows.push_back(w);
      if (w.end_s >= T) break;
    }
  }
  return out;
}

Estimate estimate(const MotionSignal& motion, std::span<const double> beats_s,
                  const Alignment& given, const Options& options,
                  std::span<const std::vector<double>> other_grids) {
  options.validate();
  Estimate est;
  est.alignment = given;
  const Grid grid(beats_s);
  const double T = duration_of(motion);
  const double P = median_period(beats_s);
  est.grid_period_s = P;
  if (grid.size() < 4 || !(T > 0.0) || !std::isfinite(P) || !(P > 0.0)) return est;
  const double drift = options.max_drift;
  const auto cells = [&](double cycle_s) { return std::max(1.0, 2.0 * drift * T / cycle_s); };

  // 1. The pauses around the beat, on the music's grid and on the other levels offered.
  double pause_p = 1.0;
  double pause_ratio = 1.0;
  bool pause_at_bound = false;
  std::size_t pause_grid = 0;
  if (motion.candidates_s.size() >= kMinCandidates) {
    const auto grids_tried = static_cast<double>(1 + other_grids.size());
    for (std::size_t g = 0; g <= other_grids.size(); ++g) {
      const std::span<const double> b = g == 0 ? beats_s : std::span<const double>(other_grids[g - 1]);
      const Grid gg(b);
      const double period = median_period(b);
      if (gg.size() < 4 || !(period > 0.0)) continue;
      std::size_t n = 0;
      const auto resultant = [&](double ratio) {
        return pause_resultant(motion.candidates_s, gg, Alignment{given.offset_s, ratio}, &n);
      };
      const auto [ratio, R, at_bound] = maximise_ratio(resultant, drift, kStepCycles * period / T);
      (void)resultant(ratio);  // n at the best ratio
      const double p =
          std::min(1.0, rayleigh_p(static_cast<double>(n), R) * cells(period) * grids_tried);
      if (p < pause_p) {
        pause_p = p;
        pause_ratio = ratio;
        pause_at_bound = at_bound;
        pause_grid = g;
      }
    }
  }
  // 2. The energy, at the beat and at bars of 2, 3 and 4 beats (not needed when the pauses
  // already tell both the offset and the drift).
  double energy_p = 1.0;
  double energy_ratio = 1.0;
  bool energy_at_bound = false;
  Lock energy_best;
  if (!(pause_p < kStrongP)) {
    // One grid of ratios for every cycle length (its step a quarter of a beat's drift over the
    // take, the finest any length needs), all four locks per ratio in one pass; then the best
    // cycle length alone refined by golden section.
    const double lo = 1.0 - drift;
    auto steps = static_cast<std::size_t>(std::ceil(2.0 * drift / (kEnergyStepCycles * P / T)));
    steps = drift > 0.0 ? std::clamp<std::size_t>(steps, 2, kMaxGridSteps - 1) : 0;
    const double h = steps > 0 ? 2.0 * drift / static_cast<double>(steps) : 0.0;
    std::array<double, detail::kCycles> best_lock{};
    std::array<double, detail::kCycles> best_ratio{};
    best_lock.fill(-1.0);
    for (std::size_t i = 0; i <= steps; ++i) {
      const double ratio = steps > 0 ? lo + h * static_cast<double>(i) : 1.0;
      const auto locks = detail::energy_locks(motion, grid, Alignment{given.offset_s, ratio});
      for (std::size_t c = 0; c < detail::kCycles; ++c) {
        if (locks[c].lock > best_lock[c]) {
          best_lock[c] = locks[c].lock;
          best_ratio[c] = ratio;
        }
      }
    }
    std::size_t best_c = 0;
    for (std::size_t c = 0; c < detail::kCycles; ++c) {
      const Lock l = energy_lock(motion, grid, Alignment{given.offset_s, best_ratio[c]}, static_cast<int>(c + 1));
      const double p = std::min(1.0, l.p_value * cells(static_cast<double>(c + 1) * P));
      if (p < energy_p || (p == energy_p && l.lock > energy_best.lock)) {
        energy_p = p;
        best_c = c;
        energy_best = l;
      }
    }
    const int m = static_cast<int>(best_c + 1);
    const auto lock_of = [&](double ratio) {
      return energy_lock(motion, grid, Alignment{given.offset_s, ratio}, m).lock;
    };
    const double centre = best_ratio[best_c];
    const auto [ratio, value, at_bound] = refine_ratio(lock_of, centre, h, drift);
    (void)value;
    energy_ratio = ratio;
    energy_at_bound = at_bound;
    const Lock l = energy_lock(motion, grid, Alignment{given.offset_s, ratio}, m);
    if (l.lock >= energy_best.lock) {
      energy_best = l;
      energy_p = std::min(1.0, l.p_value * cells(static_cast<double>(m) * P));
    } else {
      energy_ratio = centre;
    }
  }

  if (pause_p < kStrongP) {
    est.basis = "pauses";
    est.beats_per_cycle = 1;
    est.p_value = pause_p;
    est.drift_at_bound = pause_at_bound;
    est.grid = pause_grid;
    const std::span<const double> pb =
        pause_grid == 0 ? beats_s : std::span<const double>(other_grids[pause_grid - 1]);
    const Grid pg(pb);
    const double PP = median_period(pb);
    est.grid_period_s = PP;
    Alignment a{given.offset_s, pause_ratio};
    // The offset that puts the pauses' mean phase on the beat (twice: the first step moves the
    // pauses across beats whose periods differ a little).
    for (int it = 0; it < 2; ++it) {
      const PhaseStats st = phase_stats(pause_phases(motion.candidates_s, pg, a), 1);
      a.offset_s -= st.mean_phase * PP;
    }
    const double search_here = options.search_s > 0.0 ? options.search_s : PP;
    double correction = a.offset_s - given.offset_s;
    if (std::abs(correction) > search_here) {
      correction = std::copysign(search_here, correction);
      est.offset_at_bound = true;
    }
    a.offset_s = given.offset_s + correction;
    est.alignment = a;
    const PhaseStats at_given = phase_stats(pause_phases(motion.candidates_s, pg, given), 1);
    const PhaseStats at_est = phase_stats(pause_phases(motion.candidates_s, pg, a), 1);
    est.statistic_given = static_cast<double>(at_given.n) * at_given.resultant_length * at_given.resultant_length;
    est.statistic = static_cast<double>(at_est.n) * at_est.resultant_length * at_est.resultant_length;
    // Standard errors: the trend of the pauses' phase across windows, else the circular one.
    std::vector<std::array<double, 3>> points;
    const double w = std::max(options.window_s / 2.0, 8.0 * PP);
    for (double t0 = 0.0; t0 < T; t0 += w) {
      const PhaseStats s = phase_stats(pause_phases(motion.candidates_s, pg, a, 1, t0, t0 + w), 1);
      if (s.n >= 3) {
        points.push_back({t0 + w / 2.0, s.mean_phase,
                          static_cast<double>(s.n) * s.resultant_length * s.resultant_length});
      }
    }
    const Trend tr = phase_trend(points);
    if (std::isfinite(tr.slope_se)) {
      est.rate_ratio_se = tr.slope_se * PP * a.rate_ratio;
      est.offset_se_s = tr.intercept_se * PP;
    } else {
      const double se = std::isfinite(at_est.mean_phase_se) ? at_est.mean_phase_se : 0.5;
      est.offset_se_s = se * PP;
      est.rate_ratio_se = se * PP * std::sqrt(12.0) / T;
    }
  } else if (energy_p < kStrongP) {
    est.basis = "energy";
    est.beats_per_cycle = energy_best.beats_per_cycle;
    est.p_value = energy_p;
    est.drift_at_bound = energy_at_bound;
    est.alignment = Alignment{given.offset_s, energy_ratio};
    const Lock at_given = energy_lock(motion, grid, given, energy_best.beats_per_cycle);
    est.statistic_given = at_given.effective_cycles * at_given.lock * at_given.lock;
    est.statistic = energy_best.effective_cycles * energy_best.lock * energy_best.lock;
    const double cycle = static_cast<double>(energy_best.beats_per_cycle) * P;
    std::vector<std::array<double, 3>> points;
    const double w = std::max(options.window_s / 2.0, 6.0 * cycle);
    for (double t0 = 0.0; t0 < T; t0 += w) {
      const Lock l = energy_lock(motion, grid, est.alignment, energy_best.beats_per_cycle, t0, t0 + w);
      if (l.cycles >= 3) {
        points.push_back({t0 + w / 2.0, -l.peak_phase, l.effective_cycles * l.lock * l.lock});
      }
    }
    const Trend tr = phase_trend(points);
    est.rate_ratio_se = std::isfinite(tr.slope_se)
                            ? tr.slope_se * cycle * energy_ratio
                            : cycle * std::sqrt(12.0) / T /
                                  std::max(1.0, std::sqrt(energy_best.effective_cycles) * energy_best.lock);
  }
  return est;
}

namespace {

/// Beats (song time) in the motion time of alignment `a`.
std::vector<double> beats_motion(std::span<const double> song, const Alignment& a) {
  std::vector<double> out;
  out.reserve(song.size());
  for (double b : song) out.push_back(a.motion_time_s(b));
  return out;
}

/// Whether `e` is applied, and why in words; fills the evidence at the given alignment and at
/// the estimate (on the grid the estimate was found on).
struct Decision {
  bool apply = false;
  std::string why;
  keypose::Evidence evidence_given;
  keypose::Evidence evidence_estimate;
};

Decision decide(const motion::Clip& clip, const pause::Result& pauses, std::span<const double> beats_s,
                std::span<const std::vector<double>> other_grids, const Alignment& given,
                const Estimate& e, const Options& options) {
  Decision d;
  const Alignment& a = e.alignment;
  const std::string what = "offset " + ms(a.offset_s - given.offset_s) + ", drift " + ppm(a.rate_ratio);
  const std::span<const double> grid =
      e.grid == 0 ? beats_s : std::span<const double>(other_grids[e.grid - 1]);
  d.evidence_given =
      keypose::keypose_evidence(clip, beats_motion(grid, given), pauses.candidates, options.keypose_window_s);
  d.evidence_estimate =
      keypose::keypose_evidence(clip, beats_motion(grid, a), pauses.candidates, options.keypose_window_s);
  const double before = d.evidence_given.p_value;
  const double after = d.evidence_estimate.p_value;
  std::ostringstream why;
  if (e.basis == "pauses") {
    d.apply = after < kStrongP && after * kImprovementFactor <= before;
    if (e.grid != 0 && d.apply) {
      // Found on another metrical level: only when the pauses follow that level, not the
      // music's (the beat level's own rule, level.hpp). An offset read on a slower grid is known
      // only modulo its longer period, and pauses once per bar would otherwise pull the music
      // by most of a beat.
      const keypose::Evidence music = keypose::keypose_evidence(
          clip, beats_motion(beats_s, a), pauses.candidates, options.keypose_window_s);
      if (after * kOtherLevelFactor > music.p_value) {
        d.apply = false;
        why << "the pauses follow another metrical level (p " << p_text(e.p_value) << "): estimate "
            << what << "; keypose evidence there p " << p_text(before) << " → " << p_text(after)
            << ", but on the music's beats p " << p_text(music.p_value)
            << ": the dance follows the music's level as much, so that estimate is not used";
      }
    }
    if (why.tellp() == 0) {
      why << "the pauses follow the beat" << (e.grid == 0 ? std::string() : " of another metrical level")
          << " (p " << p_text(e.p_value) << "): estimate " << what << "; keypose evidence p "
          << p_text(before) << " → " << p_text(after)
          << (d.apply ? ": applied" : ": not a clear improvement, the given sync is used");
    }
  } else {
    const bool significant = std::abs(a.rate_ratio - 1.0) > 2.0 * e.rate_ratio_se;
    const bool gain = e.statistic - e.statistic_given >= kMinStatisticGain;
    const bool keeps = !(d.evidence_given.locked && !d.evidence_estimate.locked);
    d.apply = significant && gain && keeps;
    why << "the motion's energy follows "
        << (e.beats_per_cycle == 1 ? std::string("the beat")
                                   : "a bar of " + std::to_string(e.beats_per_cycle) + " beats")
        << " (p " << p_text(e.p_value) << "), not the pauses: estimate drift " << ppm(a.rate_ratio)
        << " ± " << std::round(e.rate_ratio_se * 1e6) << " ppm (the offset cannot be told)";
    if (d.apply) {
      why << ": applied";
    } else if (!significant) {
      why << ": within its error of none, not applied";
    } else if (!gain) {
      why << ": locks little better than the given clock, not applied";
    } else {
      why << ": it would lose the keyposes' beat-locking, not applied";
    }
  }
  d.why = why.str();
  return d;
}

}  // namespace

Result synchronise(const motion::Clip& clip, const pause::Result& pauses,
                   std::span<const double> beats_s, const Alignment& given, const Options& options,
                   std::span<const std::vector<double>> other_grids) {
  options.validate();
  Result r;
  r.mode = options.mode;
  r.given = given;
  r.used = given;
  const MotionSignal signal = motion_signal(clip, pauses);
  r.evidence_given = keypose::keypose_evidence(clip, beats_motion(beats_s, given), pauses.candidates,
                                               options.keypose_window_s);
  if (options.mode == Mode::off) {
    r.decision = "sync off: the offset and clock of the files (or options) are used as they are";
    r.measure = measure(signal, beats_s, given, options.window_s);
    return r;
  }
  r.estimate = estimate(signal, beats_s, given, options, other_grids);
  if (r.estimate.basis == "none") {
    r.decision =
        "no estimate: neither the pauses nor the motion's energy follow the beats strongly enough "
        "(p < " + p_text(kStrongP) + " after the search) to tell the offset or the drift; the given sync is used";
  } else {
    Decision d = decide(clip, pauses, beats_s, other_grids, given, r.estimate, options);
    if (!d.apply && r.estimate.grid != 0) {
      // The pauses followed another level but the dance does not: estimate again on the music's
      // beats alone (its pauses, else its energy).
      const Estimate again = estimate(signal, beats_s, given, options);
      if (again.basis != "none") {
        Decision d2 = decide(clip, pauses, beats_s, other_grids, given, again, options);
        d2.why = d.why + "; " + d2.why;
        r.estimate = again;
        d = std::move(d2);
      } else {
        d.why += "; on the music's beats alone there is no estimate either: the given sync is used";
      }
    }
    r.decision = d.why;
    r.evidence_given = d.evidence_given;
    r.evidence_estimate = d.evidence_estimate;
    const Estimate& e = r.estimate;
    if (d.apply) {
      r.used = e.alignment;
      r.applied = !(e.alignment == given);
    }
    if (e.offset_at_bound) {
      r.warnings.push_back(
          "the offset search ended on its bound (±" +
          ::keypose::detail::shortest(options.search_s > 0.0 ? options.search_s : e.grid_period_s) +
          " s): the true offset may lie beyond; widen it with --sync-search-s (the pauses fix it "
          "only modulo one beat)");
    }
    if (e.drift_at_bound) {
      r.warnings.push_back("the drift search ended on its bound (±" +
                           ::keypose::detail::shortest(options.max_drift * 100.0) +
                           " %): the clocks may differ by more");
    }
  }
  r.measure = measure(signal, beats_s, r.used, options.window_s);
  return r;
}

}  // namespace keypose::sync
