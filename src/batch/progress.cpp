#include "keypose/batch/progress.hpp"

#include <algorithm>
#include <cmath>

namespace keypose::batch {

std::string clock_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto t = static_cast<long long>(std::llround(seconds));
  char buf[32];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lld:%02lld", t / 60, t % 60);
  }
  return buf;
}

Progress::Progress(std::FILE* out, bool terminal, std::size_t total, std::size_t width)
    : out_(out), terminal_(terminal), total_(total), width_(std::max<std::size_t>(width, 40)), start_(Clock::now()) {
  if (terminal_ && total_ > 0) {
    std::fprintf(out_, "\r\033[K%s", line(start_).c_str());  // 0/N before the first item ends
    std::fflush(out_);
  }
}

double Progress::rate_per_s(Clock::time_point now) const {
  const std::size_t ran = done_ - resumed_;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (ran == 0 || elapsed <= 0.0) return 0.0;
  return static_cast<double>(ran) / elapsed;
}

double Progress::eta_s(Clock::time_point now) const {
  if (done_ >= total_) return 0.0;
  const double rate = rate_per_s(now);
  if (rate <= 0.0) return -1.0;
  return static_cast<double>(total_ - done_) / rate;
}

std::string Progress::line(Clock::time_point now) const {
  char tail[160];
  const double rate = rate_per_s(now);
  std::snprintf(tail, sizeof tail, " %zu/%zu  %zu failed  %.2f/s  ETA %s", done_, total_, failed_, rate,
                clock_text(eta_s(now)).c_str());
  const std::size_t text = std::string(tail).size();
  const std::size_t bar = width_ > text + 12 ? std::min<std::size_t>(width_ - text - 3, 30) : 10;
  const std::size_t filled = total_ == 0 ? bar : bar * done_ / total_;
  return "[" + std::string(filled, '#') + std::string(bar - filled, ' ') + "]" + tail;
}

void Progress::item_done(const ItemRecord& record) {
  ++done_;
  if (record.status != "ok") ++failed_;
  if (record.resumed) ++resumed_;
  const auto now = Clock::now();
  if (terminal_) {
    // Failures stay on the screen above the status line; the line is redrawn in place.
    if (record.status != "ok") {
      std::fprintf(out_, "\r\033[Kfailed %s: %s\n", record.name.c_str(), record.error.c_str());
    }
    std::fprintf(out_, "\r\033[K%s", line(now).c_str());
  } else {
    const char* what = record.status != "ok" ? "failed" : (record.resumed ? "skipped (finished earlier)" : "ok");
    std::fprintf(out_, "[%zu/%zu] %s %s", done_, total_, what, record.name.c_str());
    if (record.status != "ok") {
      std::fprintf(out_, ": %s", record.error.c_str());
    } else if (!record.resumed) {
      std::fprintf(out_, " (%.1f s)", record.wall_s);
    }
    std::fprintf(out_, "\n");
  }
  std::fflush(out_);
}

void Progress::finish() {
  if (terminal_ && total_ > 0) std::fprintf(out_, "\n");
  std::fflush(out_);
}

}  // namespace keypose::batch
