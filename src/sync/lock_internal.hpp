// The energy lock of sync.hpp, shared by the sync and the beat level.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>

#include "keypose/sync/sync.hpp"
#include "sync/grid_internal.hpp"

namespace keypose::sync::detail {

/// Cycle lengths the locks are measured at: 1 (the beat) to 4 beats.
inline constexpr std::size_t kCycles = 4;

/// The locks of the motion energy to cycles of 1 … kCycles beats of `grid`, over motion times
/// [t_lo, t_hi) (sync.hpp, "energy lock"), in one pass over the frames.
std::array<Lock, kCycles> energy_locks(const MotionSignal& motion, const Grid& grid,
                                       const Alignment& alignment,
                                       double t_lo = -std::numeric_limits<double>::infinity(),
                                       double t_hi = std::numeric_limits<double>::infinity());

/// One of them: the lock to cycles of `beats_per_cycle` (1 … kCycles) beats.
Lock energy_lock(const MotionSignal& motion, const Grid& grid, const Alignment& alignment,
                 int beats_per_cycle, double t_lo = -std::numeric_limits<double>::infinity(),
                 double t_hi = std::numeric_limits<double>::infinity());

/// A p-value in two significant digits, for the decisions' words ("0.014", "5.4e-17").
inline std::string p_text(double p) {
  std::ostringstream ss;
  ss.precision(2);
  ss << p;
  return ss.str();
}

}  // namespace keypose::sync::detail
