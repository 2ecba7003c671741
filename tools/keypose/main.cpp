// keypose — the command-line tool. Parses arguments, calls the library, maps errors to exit
// codes: 0 ok, 1 usage (bad arguments or options), 2 bad input, 3 internal error.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "keypose/beat/tracker.hpp"
#include "keypose/demo/score.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/error.hpp"
#include "keypose/pause/weights.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/report/write.hpp"

namespace {

namespace fs = std::filesystem;
using keypose::pipeline::AnalyzeOptions;

constexpr int kExitOk = 0;
constexpr int kExitUsage = 1;
constexpr int kExitInput = 2;
constexpr int kExitInternal = 3;

// Options shared by `analyze` and `demo`, bound to CLI11 flags.
struct AnalyzeFlags {
  std::string audio;
  double audio_offset_s = 0.0;
  bool audio_offset_given = false;
  std::string pose = "heading";
  std::size_t dim = 3;
  double window_s = 0.1;
  double min_bpm = 60.0;
  double max_bpm = 180.0;
  std::string energy = "speed";
  double threshold_quantile = 0.5;
  double threshold_m_s = 0.0;
  double velocity_window_s = 0.2;
  double minimum_half_window_s = 0.1;
  std::string weights_file;
  double default_weight = 1.0;
  std::size_t frozen_min_frames = 2;

  void add_to(CLI::App& cmd, bool with_audio) {
    if (with_audio) {
      cmd.add_option("--audio", audio, "Song file (WAV, FLAC, OGG, MP3); default: the song in a dance folder");
      cmd.add_option("--audio-offset-s", audio_offset_s,
                     "Song time (s) at which motion frame 0 plays; default: from the motion's files")
          ->each([this](const std::string&) { audio_offset_given = true; });
    }
    cmd.add_option("--pose", pose, "Pose space for PCA: world | relative | heading")
        ->check(CLI::IsMember({"world", "relative", "heading"}))
        ->capture_default_str();
    cmd.add_option("--dim", dim, "Latent dimension d (the paper's choice: 3)")->capture_default_str();
    cmd.add_option("--window-s", window_s, "A candidate within ± this of a beat makes a keypose (s)")
        ->capture_default_str();
    cmd.add_option("--min-bpm", min_bpm, "Slowest tempo searched (BPM)")->capture_default_str();
    cmd.add_option("--max-bpm", max_bpm, "Fastest tempo searched (BPM)")->capture_default_str();
    cmd.add_option("--energy", energy,
                   "Energy form: speed (Σ w|v|, default) | vector (|Σ w v|, the paper's formula read literally)")
        ->check(CLI::IsMember({"speed", "vector"}))
        ->capture_default_str();
    cmd.add_option("--threshold-quantile", threshold_quantile,
                   "Pause threshold: this quantile of each energy's own values")
        ->capture_default_str();
    cmd.add_option("--threshold-m-s", threshold_m_s,
                   "Pause threshold as a fixed speed in m/s (replaces --threshold-quantile)");
    cmd.add_option("--velocity-window-s", velocity_window_s,
                   "Savitzky-Golay differentiation window (s)")
        ->capture_default_str();
    cmd.add_option("--minimum-half-window-s", minimum_half_window_s,
                   "A local minimum is the lowest value within ± this (s)")
        ->capture_default_str();
    cmd.add_option("--weights", weights_file, "Marker weights file: lines \"name,weight\"")
        ->check(CLI::ExistingFile);
    cmd.add_option("--default-weight", default_weight, "Weight of markers a --weights file does not list")
        ->capture_default_str();
    cmd.add_option("--frozen-min-frames", frozen_min_frames,
                   "Runs of at least this many bit-identical frames are frozen capture (0 = off)")
        ->capture_default_str();
  }

  AnalyzeOptions options() const {
    AnalyzeOptions o;
    o.audio_path = audio;
    if (audio_offset_given) o.audio_offset_s = audio_offset_s;
    o.reduce.space = keypose::reduce::parse_pose_space(pose);
    o.reduce.dim = dim;
    o.keypose.window_s = window_s;
    o.beat.min_bpm = min_bpm;
    o.beat.max_bpm = max_bpm;
    o.pause.form = energy == "vector" ? keypose::pause::EnergyForm::vector_sum
                                      : keypose::pause::EnergyForm::speed_sum;
    o.pause.threshold_quantile = threshold_quantile;
    if (threshold_m_s > 0.0) {
      o.pause.threshold_mode = keypose::pause::ThresholdMode::absolute;
      o.pause.threshold_m_s = threshold_m_s;
    }
    o.pause.velocity_window_s = velocity_window_s;
    o.pause.minimum_half_window_s = minimum_half_window_s;
    o.prepare.frozen_min_frames = frozen_min_frames;
    return o;
  }
};

std::string pct(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%5.1f", 100.0 * x);
  return buf;
}

void print_summary(const keypose::pipeline::AnalyzeResult& r, const std::string& out_dir) {
  std::printf("motion   %s: %zu frames at %g Hz (%zu valid), %zu markers\n", r.clip.source().c_str(),
              r.clip.frames(), r.clip.rate_hz(), r.clip.valid_frames(), r.clip.markers());
  std::printf("song     %s: %.1f s, offset %.2f s\n", r.audio.path.c_str(), r.audio.duration_s,
              r.audio.offset_s);
  std::printf("tempo    %.1f BPM, %zu beats in the motion\n", r.beats.tempo_bpm, r.beats_motion_s.size());
  std::printf("pauses   %zu candidates (%zu global, %zu local minima)\n", r.pauses.candidates.size(),
              r.pauses.minima_global, r.pauses.minima_local);
  std::printf("keyposes %zu (%.0f %% of the beats)\n", r.keyposes.keyposes.size(),
              r.beats_motion_s.empty() ? 0.0
                                       : 100.0 * static_cast<double>(r.keyposes.keyposes.size()) /
                                             static_cast<double>(r.beats_motion_s.size()));
  std::printf("PCA      pose space %s, d = %zu\n", keypose::reduce::to_string(r.reduction.space),
              r.reduction.dim);
  std::printf("  basis       rho(1)  rho(2)  rho(3)  rho(4)  rho(5)   error_total_m  mean_marker_error_m\n");
  for (const keypose::reduce::BasisResult* b :
       {r.reduction.keypose.get(), r.reduction.uniform.get(), r.reduction.all_frames.get()}) {
    if (b == nullptr) continue;
    std::printf("  %-10s", b->name.c_str());
    for (double c : b->contribution) std::printf("  %s%%", pct(c).c_str());
    std::printf("  %14.3f  %19.4f\n", b->errors.error_total_m, b->errors.mean_marker_error_m);
  }
  for (const auto& w : r.warnings) std::printf("warning  %s\n", w.c_str());
  std::printf("results  %s\n", out_dir.c_str());
}

AnalyzeOptions finish_options(const AnalyzeFlags& flags, const keypose::motion::Clip& clip) {
  AnalyzeOptions o = flags.options();
  if (!flags.weights_file.empty()) {
    o.pause.weights = keypose::pause::read_weights(flags.weights_file, clip.names(), flags.default_weight);
  }
  return o;
}

int run_analyze(const std::string& motion_path, const std::string& out_dir, const AnalyzeFlags& flags) {
  const AnalyzeOptions base = flags.options();
  base.validate();
  keypose::motion::Clip clip = keypose::pipeline::load_motion(motion_path, base.prepare);
  const AnalyzeOptions o = finish_options(flags, clip);
  const auto result = keypose::pipeline::analyze(std::move(clip), o);
  keypose::report::write_analysis(result, out_dir);
  print_summary(result, out_dir);
  return kExitOk;
}

int run_beats(const std::string& audio, double min_bpm, double max_bpm) {
  keypose::beat::TrackOptions o;
  o.min_bpm = min_bpm;
  o.max_bpm = max_bpm;
  const auto r = keypose::beat::track_file(audio, o);
  for (const auto& w : r.warnings) std::fprintf(stderr, "keypose beats: warning: %s\n", w.c_str());
  std::string out = keypose::report::beats_txt(r.beats_s);
  std::fwrite(out.data(), 1, out.size(), stdout);
  return kExitOk;
}

int run_demo(const std::string& out_dir, const keypose::demo::DemoOptions& demo_options,
             const AnalyzeFlags& flags) {
  demo_options.validate();
  const AnalyzeOptions base = flags.options();
  base.validate();
  const fs::path input = fs::path(out_dir) / "input";
  std::printf("demo     writing a synthetic dance and its song to %s\n", input.string().c_str());
  const keypose::demo::Truth truth = keypose::demo::write_demo_dance(input.string(), demo_options);
  keypose::motion::Clip clip = keypose::pipeline::load_motion(input.string(), base.prepare);
  const AnalyzeOptions o = finish_options(flags, clip);
  const double rate = clip.rate_hz();
  const auto result = keypose::pipeline::analyze(std::move(clip), o);
  keypose::report::write_analysis(result, out_dir,
                                  {{"truth.json", keypose::demo::truth_to_json(truth, rate)}});
  print_summary(result, out_dir);
  std::vector<std::size_t> found;
  for (const auto& k : result.keyposes.keyposes) found.push_back(k.frame);
  const auto s = keypose::demo::score_frames(truth.keypose_frames, found, 1);
  std::printf("truth    tempo %.1f BPM; %zu true keyposes, %zu found, %zu matched within ±1 frame: "
              "precision %.3f, recall %.3f\n",
              truth.tempo_bpm, s.truth, s.detected, s.matched, s.precision, s.recall);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"keypose — keyposes of a dance and a low-dimensional representation built from them"};
  app.set_version_flag("--version", std::string("keypose ") + keypose::version());
  app.require_subcommand(1);

  // analyze
  auto* analyze = app.add_subcommand(
      "analyze", "Find the keyposes of a dance and build its PCA representations");
  std::string motion_path, out_dir;
  AnalyzeFlags analyze_flags;
  analyze->add_option("MOTION", motion_path, "A dance folder (skeletons.json, config.json, audio.*)")
      ->required();
  analyze->add_option("--out", out_dir, "Output folder (created; files replaced all or nothing)")->required();
  analyze_flags.add_to(*analyze, true);

  // beats
  auto* beats = app.add_subcommand("beats", "Print the beat times (s) of a song, one per line");
  std::string beats_audio;
  double beats_min_bpm = 60.0, beats_max_bpm = 180.0;
  beats->add_option("AUDIO", beats_audio, "Song file (WAV, FLAC, OGG, MP3)")->required();
  beats->add_option("--min-bpm", beats_min_bpm, "Slowest tempo searched (BPM)")->capture_default_str();
  beats->add_option("--max-bpm", beats_max_bpm, "Fastest tempo searched (BPM)")->capture_default_str();

  // demo
  auto* demo = app.add_subcommand(
      "demo", "Synthesise a dance with known keyposes and music to match, then analyse it");
  std::string demo_out;
  keypose::demo::DemoOptions demo_options;
  AnalyzeFlags demo_flags;
  demo->add_option("--out", demo_out, "Output folder: input/ (the dance), results, truth.json")->required();
  demo->add_option("--tempo-bpm", demo_options.tempo_bpm, "Tempo of the song")->capture_default_str();
  demo->add_option("--duration-s", demo_options.duration_s, "Length of the dance (s)")->capture_default_str();
  demo->add_option("--seed", demo_options.seed, "Random seed (noise, sway)")->capture_default_str();
  demo->add_option("--noise-m", demo_options.marker_noise_m, "Marker noise, standard deviation (m)")
      ->capture_default_str();
  demo_flags.add_to(*demo, false);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  try {
    if (*analyze) return run_analyze(motion_path, out_dir, analyze_flags);
    if (*beats) return run_beats(beats_audio, beats_min_bpm, beats_max_bpm);
    if (*demo) return run_demo(demo_out, demo_options, demo_flags);
  } catch (const keypose::OptionError& e) {
    std::fprintf(stderr, "keypose: bad option: %s\n", e.what());
    return kExitUsage;
  } catch (const keypose::InputError& e) {
    std::fprintf(stderr, "keypose: %s\n", e.what());
    return kExitInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "keypose: out of memory\n");
    return kExitInternal;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "keypose: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitUsage;
}
