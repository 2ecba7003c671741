// The motion stage on one long capture, once, in its own process so that its peak memory can be
// read: energy and pause candidates, keyposes on a beat grid, the three PCA bases, projection and
// reconstruction of every frame (as `keypose analyze` runs them).
//
//   build-bench/bench/motion_stage [--seconds 3600] [--rate-hz 120] [--markers 60] [--json]
//
// Prints each step's wall time, marker-samples per second per core over the stage (frames ×
// markers / the stage's CPU seconds on its one thread), and the process's peak resident memory
// against the size of the positions (frames × markers × 3 doubles).
#include <sys/resource.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "keypose/keypose/select.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"
#include "keypose/reduce/pca.hpp"
#include "synthetic_capture.hpp"

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU time of the calling thread: "per core" whatever else the machine runs.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) * 1024.0;  // Linux: kilobytes
}

double number_after(int& i, int argc, char** argv) {
  if (i + 1 >= argc) {
    std::fprintf(stderr, "motion_stage: %s needs a value\n", argv[i]);
    std::exit(2);
  }
  char* end = nullptr;
  const double v = std::strtod(argv[++i], &end);
  if (end == argv[i] || *end != '\0' || !(v > 0)) {
    std::fprintf(stderr, "motion_stage: %s: expected a positive number, got \"%s\"\n", argv[i - 1],
                 argv[i]);
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 3600.0, rate_hz = 120.0, markers = 60.0;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0) {
      seconds = number_after(i, argc, argv);
    } else if (std::strcmp(argv[i], "--rate-hz") == 0) {
      rate_hz = number_after(i, argc, argv);
    } else if (std::strcmp(argv[i], "--markers") == 0) {
      markers = number_after(i, argc, argv);
    } else if (std::strcmp(argv[i], "--json") == 0) {
      json = true;
    } else {
      std::fprintf(stderr, "usage: motion_stage [--seconds S] [--rate-hz R] [--markers N] [--json]\n");
      return 2;
    }
  }
  const auto n_markers = static_cast<std::size_t>(markers);
  if (n_markers < 4) {
    std::fprintf(stderr, "motion_stage: --markers must be at least 4\n");
    return 2;
  }
  using keypose::motion::Clip;
  auto t0 = std::chrono::steady_clock::now();
  const Clip clip = keypose::motion::prepare(keypose::bench::synthetic_capture(seconds, rate_hz, n_markers));
  const double prepare_s = seconds_since(t0);
  const double positions_bytes = static_cast<double>(clip.positions_m().size()) * sizeof(double);

  std::vector<double> beats;
  for (double b = 0.0; b <= clip.last_frame_s(); b += 0.5) beats.push_back(b);

  const double cpu0 = thread_cpu_s();
  t0 = std::chrono::steady_clock::now();
  const auto pauses = keypose::pause::find_pauses(clip);
  const double pause_s = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  const auto keys = keypose::keypose::select_keyposes(clip, beats, pauses.candidates);
  const double select_s = seconds_since(t0);
  std::vector<std::size_t> frames;
  for (const auto& k : keys.keyposes) frames.push_back(k.frame);
  t0 = std::chrono::steady_clock::now();
  const auto reduction = keypose::reduce::reduce(clip, frames);
  const double reduce_s = seconds_since(t0);
  const double cpu_s = thread_cpu_s() - cpu0;

  const double stage_s = pause_s + select_s + reduce_s;
  const double samples = static_cast<double>(clip.frames()) * static_cast<double>(clip.markers());
  const double rate = samples / cpu_s;
  const double peak = peak_rss_bytes();
  if (json) {
    std::printf(
        "{\"frames\": %zu, \"markers\": %zu, \"keyposes\": %zu, \"prepare_s\": %.4f, "
        "\"pauses_s\": %.4f, \"select_s\": %.4f, \"reduce_s\": %.4f, \"stage_s\": %.4f, "
        "\"stage_cpu_s\": %.4f, "
        "\"marker_samples_per_s\": %.0f, \"positions_bytes\": %.0f, \"peak_rss_bytes\": %.0f}\n",
        clip.frames(), clip.markers(), frames.size(), prepare_s, pause_s, select_s, reduce_s,
        stage_s, cpu_s, rate, positions_bytes, peak);
  } else {
    std::printf("capture      %zu frames × %zu markers (%.0f s at %.0f Hz), %zu keyposes\n",
                clip.frames(), clip.markers(), seconds, rate_hz, frames.size());
    std::printf("prepare      %8.3f s   (not part of the stage: reading's last step)\n", prepare_s);
    std::printf("pauses       %8.3f s   energy E_G, E_L and candidates\n", pause_s);
    std::printf("keyposes     %8.3f s\n", select_s);
    std::printf("reduce       %8.3f s   three bases: fit, project, reconstruct, errors\n", reduce_s);
    std::printf("stage        %8.3f s   wall; %.3f s of CPU: %.1f M marker-samples/s per core "
                "(target ≥ 20)\n", stage_s, cpu_s, rate / 1e6);
    std::printf("peak memory  %8.0f MB  = %.2f × the positions (%.0f MB; target ≤ 3)\n", peak / 1e6,
                peak / positions_bytes, positions_bytes / 1e6);
  }
  (void)reduction;
  return 0;
}
