// Progress of a batch on stderr: on a terminal one line redrawn in place (bar, done/total, failed,
// rate, ETA); otherwise one plain line per finished item.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>

#include "keypose/batch/run.hpp"

namespace keypose::batch {

class Progress {
 public:
  using Clock = std::chrono::steady_clock;
  /// `total` items; `terminal` = redraw one line with \r (else plain lines); `width` of the line.
  Progress(std::FILE* out, bool terminal, std::size_t total, std::size_t width = 80);
  /// An item finished (ran or resumed). Not thread-safe: RunOptions::on_item calls it under a lock.
  void item_done(const ItemRecord& record);
  /// Ends the line on a terminal.
  void finish();

  /// The status line at `now` (exposed for tests): "[####    ] 12/40  1 failed  0.80/s  ETA 0:35".
  std::string line(Clock::time_point now) const;
  /// Seconds left at the current rate of items actually run (resumed ones are instant); < 0 = unknown.
  double eta_s(Clock::time_point now) const;
  /// Items run per second since the first item started; 0 before one finished.
  double rate_per_s(Clock::time_point now) const;

 private:
  std::FILE* out_;
  bool terminal_;
  std::size_t total_, width_;
  std::size_t done_ = 0, failed_ = 0, resumed_ = 0;
  Clock::time_point start_;
};

/// "1:05" / "1:02:03".
std::string clock_text(double seconds);

}  // namespace keypose::batch
