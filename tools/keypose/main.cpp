// keypose — the command-line tool. Parses arguments, calls the library, maps errors to exit
// codes: 0 ok, 1 usage (bad arguments or options), 2 bad input, 3 internal error.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>
#include <unistd.h>
#include <utility>
#include <vector>

#include "keypose/batch/items.hpp"
#include "keypose/batch/progress.hpp"
#include "keypose/batch/run.hpp"
#include "keypose/batch/summary.hpp"
#include "keypose/beat/eval_report.hpp"
#include "keypose/beat/evaluate.hpp"
#include "keypose/beat/output.hpp"
#include "keypose/beat/tracker.hpp"
#include "keypose/compare/compare.hpp"
#include "keypose/demo/score.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/error.hpp"
#include "keypose/io/bvh.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/pause/weights.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/pipeline/settings.hpp"
#include "keypose/report/write.hpp"
#include "keypose/retime/retime.hpp"
#include "keypose/retime/write.hpp"
#include "keypose/score/alignment.hpp"
#include "keypose/study/results.hpp"
#include "keypose/study/server.hpp"
#include "keypose/study/store.hpp"
#include "keypose/study/study.hpp"
#include "keypose/vocab/vocabulary.hpp"

namespace {

namespace fs = std::filesystem;
using keypose::pipeline::AnalyzeOptions;

constexpr int kExitOk = 0;
constexpr int kExitUsage = 1;
constexpr int kExitInput = 2;
constexpr int kExitInternal = 3;

// A whole-number option, checked on its text (CLI11 would read "-1" into an unsigned as 2^64 − 1,
// and its own range checks print a 308-digit bound): `words` says which numbers it takes.
CLI::Validator whole_number(std::uint64_t lo, std::uint64_t hi, const std::string& words,
                            const std::string& help) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        std::uint64_t v = 0;
        const char* begin = text.data() + (text.starts_with('+') ? 1 : 0);
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(begin, end, v);
        const bool ok = ec == std::errc() && ptr == end && begin != end && v >= lo && v <= hi;
        return ok ? std::string() : "must be " + words + ", got " + text;
      },
      help);  // in --help beside the type, without spaces: "UINT:≥1=3"
}

// A number in seconds, metres per second …: `positive` refuses 0 and below; it must be finite.
CLI::Validator finite_number(bool positive, const std::string& words) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0.0;
        const char* begin = text.data() + (text.starts_with('+') ? 1 : 0);
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(begin, end, v);
        const bool ok = ec == std::errc() && ptr == end && begin != end && std::isfinite(v) && (!positive || v > 0.0);
        return ok ? std::string() : "must be " + words + ", got " + text;
      },
      positive ? ">0" : "FINITE");
}

constexpr std::uint64_t kAnyCount = std::numeric_limits<std::uint64_t>::max();

constexpr const char* kTakeHelp =
    "FBX, glTF, Collada: the animation to read, by the name `keypose info` lists (facts.takes); "
    "default: the first that moves a skeleton";

// How a motion file is read: shared by analyze, info and convert.
struct ReadFlags {
  double rate_hz = 0.0;
  std::string asf;
  std::string take;

  void add_to(CLI::App& cmd) {
    cmd.add_option("--rate-hz", rate_hz,
                   "Frame rate of the motion (Hz): for AMC, which stores none (default 120, CMU's), "
                   "or to replace a file's wrong rate");
    cmd.add_option("--asf", asf, "AMC: the skeleton file (default: the .asf beside the .amc)");
    cmd.add_option("--take", take, kTakeHelp);
  }
  keypose::io::ReadOptions options() const {
    keypose::io::ReadOptions o;
    o.rate_hz = rate_hz;
    o.asf_path = asf;
    o.take = take;
    return o;
  }
};

// Options shared by `analyze` and `demo`, bound to CLI11 flags. The analysis options live in the
// library (pipeline::AnalyzeSettings: the same names and defaults for the Python module); the
// outputs (--report, --report-audio, --figures) are the tool's own.
struct AnalyzeFlags {
  keypose::pipeline::AnalyzeSettings s;
  double audio_offset_s = 0.0;
  bool audio_offset_given = false;
  std::string report = "html";
  std::string report_audio = "embed";
  std::string figures = "none";

  void add_to(CLI::App& cmd, bool with_audio, bool with_outputs = true) {
    if (with_audio) {
      cmd.add_option("--rate-hz", s.rate_hz,
                     "Frame rate of the motion (Hz): for AMC, which stores none (default 120, CMU's), "
                     "or to replace a file's wrong rate");
      cmd.add_option("--asf", s.asf, "AMC: the skeleton file (default: the .asf beside the .amc)");
      cmd.add_option("--take", s.take, kTakeHelp);
      cmd.add_option("--audio", s.audio, "Song file (WAV, FLAC, OGG, MP3); default: the song in a dance folder");
      cmd.add_option("--audio-offset-s", audio_offset_s,
                     "Song time (s) at which motion frame 0 plays; default: from the motion's files")
          ->each([this](const std::string&) { audio_offset_given = true; });
    }
    cmd.add_option("--pose", s.pose, "Pose space for PCA: world | relative | heading")
        ->check(CLI::IsMember({"world", "relative", "heading"}))
        ->capture_default_str();
    cmd.add_option("--dim", s.dim, "Latent dimension d (the paper's choice: 3), 1 to 3 × the markers")
        // The text only (a whole number); the range, which depends on the markers, is the library's.
        ->check(whole_number(0, kAnyCount, "a whole number from 1 to 3 × the markers", "1..3×markers"))
        ->capture_default_str();
    cmd.add_option("--classes", s.classes,
                   "Pose vocabulary: the number of pose classes (0 = chosen from the data: the best "
                   "silhouette among the cuts within the same-pose bound, docs/method.md §8)")
        ->check(whole_number(0, kAnyCount, "0 or a whole number up to the keyposes", "0|K"))
        ->capture_default_str();
    cmd.add_option("--window-s", s.window_s, "A candidate within ± this of a beat makes a keypose (s)")
        ->capture_default_str();
    cmd.add_option("--window-centre", s.window_centre,
                   "Centre of the keypose window: beat (the paper's rule) | dancer (the beat plus "
                   "this dancer's own mean lead or lag, measured on the pauses)")
        ->check(CLI::IsMember({"beat", "dancer"}))
        ->capture_default_str();
    cmd.add_option("--dance-clock", s.dance_clock,
                   "Dance folder: span (its frames spread over the song interval config.json names) "
                   "| nominal (exactly 25 Hz from start_position)")
        ->check(CLI::IsMember({"span", "nominal"}))
        ->capture_default_str();
    cmd.add_option("--sync", s.sync,
                   "auto: estimate the offset and the drift between motion and song from the dance "
                   "and apply them when the evidence is strong | off: use the files' (or "
                   "--audio-offset-s) as they are; the sync is measured either way")
        ->check(CLI::IsMember({"auto", "off"}))
        ->capture_default_str();
    cmd.add_option("--sync-search-s", s.sync_search_s,
                   "The offset is searched within ± this of the given one (s; 0 = one beat)")
        ->capture_default_str();
    cmd.add_option("--sync-max-drift", s.sync_max_drift,
                   "Clock ratios within 1 ± this are searched (0.03 = ±3 %; 0 = offset only)")
        ->capture_default_str();
    cmd.add_option("--beat-level", s.beat_level,
                   "auto: the metrical level (×½, ×2, ×⅔, ×3/2 of the music's tempo) the motion "
                   "supports, among those the music allows | music: the music's own")
        ->check(CLI::IsMember({"auto", "music"}))
        ->capture_default_str();
    cmd.add_option("--min-bpm", s.min_bpm, "Slowest tempo searched (BPM)")->capture_default_str();
    cmd.add_option("--max-bpm", s.max_bpm, "Fastest tempo searched (BPM)")->capture_default_str();
    cmd.add_option("--tempo-hint-bpm", s.tempo_hint_bpm, "Expected tempo (BPM; 0 = none): a prior, not a constraint");
    cmd.add_flag("--constant-tempo", s.constant_tempo,
                 "One tempo and one phase for the whole song (the paper's literal beat model)");
    cmd.add_option("--energy", s.energy,
                   "Energy form: speed (Σ w|v|, default) | vector (|Σ w v|, the paper's formula read literally)")
        ->check(CLI::IsMember({"speed", "vector"}))
        ->capture_default_str();
    cmd.add_option("--threshold-quantile", s.threshold_quantile,
                   "Pause threshold: this quantile of each energy's own values")
        ->capture_default_str();
    cmd.add_option("--threshold-m-s", s.threshold_m_s,
                   "Pause threshold as a fixed speed in m/s, in (0, 1000] (replaces --threshold-quantile; "
                   "without it, the quantile)")
        ->check(finite_number(true, "a speed in (0, 1000] m/s (leave it out for --threshold-quantile)"));
    cmd.add_option("--velocity-window-s", s.velocity_window_s,
                   "Savitzky-Golay differentiation window (s)")
        ->capture_default_str();
    cmd.add_option("--minimum-half-window-s", s.minimum_half_window_s,
                   "A local minimum is the lowest value within ± this (s)")
        ->capture_default_str();
    auto* weights = cmd.add_option("--weights", s.weights, "Marker weights file: lines \"name,weight\"")
                        ->check(CLI::ExistingFile);
    cmd.add_option("--weights-preset", s.weights_preset,
                   "Marker weights by name: uniform | extremities (hands, feet and head ×2)")
        ->check(CLI::IsMember(keypose::pause::weight_presets()))
        ->excludes(weights);
    cmd.add_option("--default-weight", s.default_weight, "Weight of markers a --weights file does not list")
        ->capture_default_str();
    cmd.add_option("--frozen-min-frames", s.frozen_min_frames,
                   "Runs of at least this many bit-identical frames are frozen capture (0 = off)")
        ->check(whole_number(0, kAnyCount, "0 (off) or a whole number ≥ 2", "0|≥2"))  // 1: the library's words
        ->capture_default_str();
    cmd.add_option("--up-axis", s.up_axis,
                   "The file's up axis: x | y | z | -x | -y | -z (-z: the file's z points down); "
                   "default: what the file says, unless the data shows otherwise")
        ->check(CLI::IsMember({"x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z"}));
    cmd.add_option("--gap-fill", s.gap_fill,
                   "Filling of short gaps: none | linear | cubic (shape-preserving, no overshoot)")
        ->check(CLI::IsMember({"none", "linear", "cubic"}))
        ->capture_default_str();
    cmd.add_option("--max-gap-s", s.max_gap_s, "Gaps up to this long (s) are filled; longer ones stay gaps")
        ->capture_default_str();
    cmd.add_option("--lowpass-hz", s.lowpass_hz,
                   "Zero-phase Butterworth low-pass of the trajectories, -3 dB frequency (Hz; 0 = off)")
        ->capture_default_str();
    cmd.add_option("--centre", s.centre,
                   "Body centre: the mean of these points, NAME[,NAME…]; default: the reader's, else "
                   "the pelvis found by name, else the centroid");
    cmd.add_option("--heading", s.heading,
                   "Heading pair LEFT,RIGHT (points across the hips); default: the reader's, else found "
                   "by name");
    if (!with_outputs) return;
    cmd.add_option("--report", report, "report.html (one self-contained page: plots, tables, player): html | none")
        ->check(CLI::IsMember({"html", "none"}))
        ->capture_default_str();
    cmd.add_option("--report-audio", report_audio,
                   "The report's song: embed (inside the page) | link (a copy song.<ext> beside it) | none")
        ->check(CLI::IsMember({"embed", "link", "none"}))
        ->capture_default_str();
    cmd.add_option("--figures", figures, "Also write the figures as files into OUT/figures/: none | svg")
        ->check(CLI::IsMember({"none", "svg"}))
        ->capture_default_str();
  }

  keypose::report::OutputOptions outputs() const {
    keypose::report::OutputOptions o;
    o.html = report == "html";
    o.html_options.audio = keypose::report::parse_report_audio(report_audio);
    o.svg_figures = figures == "svg";
    return o;
  }

  keypose::pipeline::AnalyzeSettings settings() const {
    keypose::pipeline::AnalyzeSettings out = s;
    if (audio_offset_given) out.audio_offset_s = audio_offset_s;
    return out;
  }

  AnalyzeOptions options() const {
    AnalyzeOptions o = settings().options();
    o.reduce.keep_reconstructions = report == "html";  // the player's side views
    return o;
  }
};

// "1 point", "3 points".
std::string count_of(std::size_t n, const std::string& one, const std::string& many = "") {
  return std::to_string(n) + " " + (n == 1 ? one : (many.empty() ? one + "s" : many));
}

std::string pct(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%5.1f", 100.0 * x);
  return buf;
}

// The clock: the motion's rate and where it comes from, and the sync between motion and song.
void print_clock(const keypose::pipeline::AnalyzeResult& r) {
  const keypose::motion::TimeBase& tb = r.clip.time_base();
  std::printf("clock    %s", tb.rule.c_str());
  if (tb.rule == "span" || tb.rule == "nominal") {
    std::printf(": nominal %g Hz, song %.2f–%.2f s (%g frames at %g Hz)", tb.nominal_rate_hz,
                tb.span_start_s, tb.span_end_s, std::round((tb.span_end_s - tb.span_start_s) * tb.nominal_rate_hz),
                tb.nominal_rate_hz);
  }
  std::printf("\n");
  const keypose::sync::Result& s = r.sync;
  std::printf("sync     %s: %s\n", keypose::sync::to_string(s.mode), s.decision.c_str());
  if (s.applied) {
    std::printf("         applied: offset %.3f s (was %.3f s), clock ratio %.6f (%+.0f ppm); rate %g Hz\n",
                s.used.offset_s, s.given.offset_s, s.used.rate_ratio, (s.used.rate_ratio - 1.0) * 1e6,
                r.clip.rate_hz());
  }
}

// How strongly the motion follows the beat, and the keypose evidence.
void print_evidence(const keypose::pipeline::AnalyzeResult& r) {
  const keypose::sync::Measure& m = r.sync.measure;
  std::printf("lock     beat %.2f (p %.2g), bar of %d beats %.2f (p %.2g); pauses around the beat: R %.2f "
              "(Rayleigh p %.2g), mean %+.0f ms\n",
              m.beat.lock, m.beat.p_value, m.bar.beats_per_cycle, m.bar.lock, m.bar.p_value,
              m.pauses_beat.resultant_length, m.pauses_beat.rayleigh_p,
              std::isfinite(m.lag_s) ? 1000.0 * m.lag_s : 0.0);
  const keypose::keypose::Evidence& e = r.evidence;
  std::printf("evidence %s: %.0f %% of %zu beats have a pause in their window, %.0f %% by chance (p %.2g)\n",
              e.locked ? "beat-locked" : "NOT beat-locked", 100.0 * e.observed_share, e.beats,
              100.0 * e.chance_share, e.p_value);
}

// The pose vocabulary in two lines: its classes and its pattern.
void print_vocabulary(const keypose::vocab::Result& v) {
  if (v.classes.empty()) {
    std::printf("vocab    no classes (no keyposes)\n");
    return;
  }
  double spread = 0.0;
  for (const auto& c : v.classes) spread = std::max(spread, c.spread_m);
  std::printf("vocab    %s (chosen by %s; silhouette %.2f, largest spread %.0f mm)\n",
              count_of(v.classes.size(), "pose class", "pose classes").c_str(), v.chosen_by.c_str(),
              v.silhouette, 1000.0 * spread);
  std::printf("pattern  %s\n", v.pattern.text.c_str());
}

void print_summary(const keypose::pipeline::AnalyzeResult& r, const std::string& out_dir) {
  std::printf("motion   %s: %s at %g Hz (%zu valid), %s\n", r.clip.source().c_str(),
              count_of(r.clip.frames(), "frame").c_str(), r.clip.rate_hz(), r.clip.valid_frames(),
              count_of(r.clip.markers(), "marker").c_str());
  print_clock(r);
  std::printf("prepare  file in %s, up axis %s%s; %s filled, %s dropped\n",
              keypose::motion::to_string(r.clip.source_unit()),
              keypose::motion::to_string(r.clip.up_axis()),
              r.clip.up_axis_detected() ? " (detected)" : "", count_of(r.clip.filled_samples(), "sample").c_str(),
              count_of(r.clip.dropped_points().size(), "point").c_str());
  std::printf("song     %s: %.1f s, offset %.2f s\n", r.audio.path.c_str(), r.audio.duration_s,
              r.audio.offset_s);
  std::printf("tempo    %.1f BPM, %s in the motion", r.beats.tempo_bpm,
              count_of(r.beats_motion_s.size(), "beat").c_str());
  if (r.level.chosen != 0) {
    std::printf(" (the music alone: %.1f BPM; %s)", r.level.tempo_music_bpm, r.level.reason.c_str());
  }
  std::printf("\n");
  std::printf("pauses   %s (%zu global, %s)\n", count_of(r.pauses.candidates.size(), "candidate").c_str(),
              r.pauses.minima_global, count_of(r.pauses.minima_local, "local minimum", "local minima").c_str());
  std::printf("keyposes %zu (%.0f %% of the beats)\n", r.keyposes.keyposes.size(),
              r.beats_motion_s.empty() ? 0.0
                                       : 100.0 * static_cast<double>(r.keyposes.keyposes.size()) /
                                             static_cast<double>(r.beats_motion_s.size()));
  print_evidence(r);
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
  print_vocabulary(r.vocabulary);
  for (const auto& w : r.warnings) std::printf("warning  %s\n", w.c_str());
  std::printf("results  %s\n", out_dir.c_str());
}

// The last line: where to look.
void print_report_path(const std::string& out_dir, const AnalyzeFlags& flags) {
  const fs::path dir = fs::absolute(fs::path(out_dir)).lexically_normal();
  if (flags.figures == "svg") std::printf("figures  %s\n", (dir / "figures").string().c_str());
  if (flags.report == "html") std::printf("report   %s\n", (dir / "report.html").string().c_str());
}

AnalyzeOptions finish_options(const AnalyzeFlags& flags, const keypose::motion::Clip& clip) {
  AnalyzeOptions o = flags.settings().options_for(clip);
  o.reduce.keep_reconstructions = flags.report == "html";  // the player's side views
  return o;
}

// An output folder option given as "" (a shell variable that was not set): refused before any work.
void require_out(const std::string& out_dir) {
  if (out_dir.empty()) throw keypose::OptionError("--out: an output folder is needed");
}

int run_analyze(const std::string& motion_path, const std::string& out_dir, const AnalyzeFlags& flags) {
  require_out(out_dir);
  const AnalyzeOptions base = flags.options();
  base.validate();
  keypose::pipeline::Inputs in = keypose::pipeline::load_inputs(motion_path, base);
  const AnalyzeOptions o = finish_options(flags, in.clip);
  const auto result = keypose::pipeline::analyze(std::move(in.clip), o, std::move(in.song));
  keypose::report::write_analysis(result, out_dir, {}, flags.outputs());
  print_summary(result, out_dir);
  print_report_path(out_dir, flags);
  return kExitOk;
}

// `keypose score`: the analysis's front end, then its alignment figures (docs/method.md,
// "Alignment scores"), as text or JSON (report::score_json).
int run_score(const std::string& motion_path, const std::string& format, const std::string& score_rate,
              const AnalyzeFlags& flags) {
  AnalyzeOptions base = flags.options();
  base.score.rate_hz = keypose::score::parse_score_rate(score_rate);
  base.validate();
  keypose::pipeline::Inputs in = keypose::pipeline::load_inputs(motion_path, base);
  AnalyzeOptions o = finish_options(flags, in.clip);
  o.score = base.score;
  o.reduce.keep_reconstructions = false;
  const auto r = keypose::pipeline::analyze(std::move(in.clip), o, std::move(in.song));
  if (format == "json") {
    const std::string text = keypose::report::score_json(r);
    std::fwrite(text.data(), 1, text.size(), stdout);
    return kExitOk;
  }
  const keypose::score::Alignment& a = r.alignment;
  auto score_text = [](const std::optional<double>& v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4f", v.value_or(0.0));
    return v ? std::string(buf) : std::string("undefined");
  };
  std::printf("motion   %s: %s at %g Hz, %s (joint set: %s)\n", r.clip.source().c_str(),
              count_of(r.clip.frames(), "frame").c_str(), r.clip.rate_hz(),
              count_of(a.points, "point").c_str(), a.joint_set.c_str());
  std::printf("song     %s: offset %.3f s, %.1f BPM, %s on the motion\n", r.audio.path.c_str(),
              r.audio.offset_s, r.beats.tempo_bpm, count_of(a.beats_s.size(), "beat").c_str());
  if (a.resampled) {
    std::printf("scored   at %g Hz (natural cubic spline from %g Hz): %s\n", a.rate_hz,
                a.motion_rate_hz, count_of(a.frames, "frame").c_str());
  } else {
    std::printf("scored   at the motion's own %g Hz: %s\n", a.rate_hz, count_of(a.frames, "frame").c_str());
  }
  std::printf("BAS      FACT %s (%s, %zu music beats); Bailando %s (%zu music beats, %s)\n",
              score_text(a.fact.score).c_str(), count_of(a.fact.motion_beats.size(), "motion beat").c_str(),
              a.fact.music_beats.size(), score_text(a.bailando.score).c_str(), a.bailando.music_beats.size(),
              count_of(a.bailando.motion_beats.size(), "motion beat").c_str());
  print_evidence(r);
  const keypose::score::CandidateShare& k = r.keypose_candidates;
  std::printf("keyposes %zu of %zu have their nearest pause candidate within ±1 frame of the beat's frame "
              "(%.0f %%; mean %.2f frames)\n",
              k.within_1_frame, k.keyposes, 100.0 * k.share, k.mean_abs_offset_frames);
  for (const auto& w : r.warnings) std::printf("warning  %s\n", w.c_str());
  return kExitOk;
}

// Options of `beats`, bound to CLI11 flags.
struct BeatsFlags {
  std::vector<std::string> inputs;
  double min_bpm = keypose::beat::TrackOptions{}.min_bpm;
  double max_bpm = keypose::beat::TrackOptions{}.max_bpm;
  double tempo_hint_bpm = 0.0;
  bool constant_tempo = false;
  std::string format;  // "" = lines (tracking) or table (--eval)
  std::string out;
  std::string eval;
  bool from_beats = false;
  bool group_by_prefix = false;
  double eval_skip_s = keypose::beat::EvalOptions{}.skip_s;

  void add_to(CLI::App& cmd) {
    cmd.add_option("AUDIO", inputs, "Song file(s) (WAV, FLAC, OGG, MP3); several only with --eval")
        ->required();
    cmd.add_option("--min-bpm", min_bpm, "Slowest tempo searched (BPM)")->capture_default_str();
    cmd.add_option("--max-bpm", max_bpm, "Fastest tempo searched (BPM)")->capture_default_str();
    cmd.add_option("--tempo-hint-bpm", tempo_hint_bpm,
                   "Expected tempo, preferred but not imposed (BPM; 0 = none)")
        ->capture_default_str();
    cmd.add_flag("--constant-tempo", constant_tempo,
                 "One tempo and one phase for the whole song (default: the tempo may drift)");
    cmd.add_option("--format", format,
                   "Output: lines (one beat time per line, default) | tsv (Sonic Visualiser "
                   "\"TIME<tab>LABEL\") | json; with --eval: table (default) | json")
        ->check(CLI::IsMember({"lines", "tsv", "json", "table"}));
    cmd.add_option("--out", out, "Write the output to this file (atomically) instead of stdout");
    cmd.add_option("--eval", eval,
                   "Score the beats against annotations: one annotation file (one AUDIO), or a "
                   "folder holding NAME.beats or NAME.txt for each AUDIO named NAME.*");
    cmd.add_flag("--from-beats", from_beats,
                 "With --eval: the inputs are estimated-beat files (one time per line) to score, "
                 "not audio to track");
    cmd.add_flag("--group-by-prefix", group_by_prefix,
                 "With --eval: also the mean of each group of files, group = the name up to its "
                 "last '_' (gtzan_blues_00000 -> gtzan_blues)");
    cmd.add_option("--eval-skip-s", eval_skip_s,
                   "With --eval: beats before this time (s) are ignored in both lists")
        ->capture_default_str();
  }

  keypose::beat::TrackOptions track_options() const {
    keypose::beat::TrackOptions o;
    o.min_bpm = min_bpm;
    o.max_bpm = max_bpm;
    o.tempo_hint_bpm = tempo_hint_bpm;
    o.mode =
        constant_tempo ? keypose::beat::TempoMode::constant : keypose::beat::TempoMode::dynamic;
    return o;
  }
};

void print_warnings(const keypose::beat::BeatResult& r, const std::string& prefix) {
  for (const auto& w : r.warnings) {
    std::fprintf(stderr, "keypose beats: warning: %s%s\n", prefix.c_str(), w.c_str());
  }
}

// To --out (atomically) or to stdout.
void emit(const std::string& text, const std::string& out) {
  if (!out.empty()) {
    keypose::report::write_file(out, text);
    return;
  }
  std::fwrite(text.data(), 1, text.size(), stdout);
}

// The annotation file of each input: `eval` itself, or NAME.beats / NAME.txt in the folder
// `eval` for an input NAME.*. All are looked up before any tracking starts.
std::vector<std::string> annotation_files(const std::string& eval,
                                          const std::vector<std::string>& inputs) {
  std::error_code ec;
  if (fs::is_directory(eval, ec)) {
    std::vector<std::string> found;
    for (const auto& input : inputs) {
      const std::string stem = fs::path(input).stem().string();
      std::string match;
      for (const char* ext : {".beats", ".txt"}) {
        const fs::path candidate = fs::path(eval) / (stem + ext);
        if (fs::is_regular_file(candidate, ec)) {
          match = candidate.string();
          break;
        }
      }
      if (match.empty()) {
        throw keypose::InputError(input + ": no annotation in " + eval + " (looked for " + stem +
                                  ".beats and " + stem + ".txt)");
      }
      found.push_back(match);
    }
    return found;
  }
  if (!fs::is_regular_file(eval, ec)) {
    throw keypose::InputError(eval + ": no such annotation file or folder");
  }
  if (inputs.size() != 1) {
    throw keypose::OptionError("--eval: an annotation file scores exactly one input, got " +
                               std::to_string(inputs.size()) +
                               "; give a folder of NAME.beats files to score several");
  }
  return {eval};
}

int run_eval(const BeatsFlags& f, const keypose::beat::TrackOptions& track) {
  using keypose::beat::FileScore;
  if (f.format == "lines" || f.format == "tsv") {
    throw keypose::OptionError("--format: with --eval, must be table or json, got " + f.format);
  }
  keypose::beat::EvalOptions eval_options;
  eval_options.skip_s = f.eval_skip_s;
  eval_options.validate();
  const std::vector<std::string> annotations = annotation_files(f.eval, f.inputs);
  std::vector<FileScore> scores;
  for (std::size_t i = 0; i < f.inputs.size(); ++i) {
    FileScore s;
    s.input = f.inputs[i];
    s.name = fs::path(s.input).stem().string();
    s.annotation = annotations[i];
    const std::vector<double> reference = keypose::beat::read_beat_annotations(s.annotation);
    std::vector<double> estimated;
    if (f.from_beats) {
      estimated = keypose::beat::read_beat_annotations(s.input);
    } else {
      const auto start = std::chrono::steady_clock::now();
      keypose::beat::BeatResult r = keypose::beat::track_file(s.input, track);
      s.tracking_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      print_warnings(r, s.name + ": ");
      s.tempo_bpm = r.tempo_bpm;
      s.audio_s = r.duration_s;
      estimated = std::move(r.beats_s);
    }
    s.scores = keypose::beat::evaluate_beats(reference, estimated, eval_options);
    scores.push_back(std::move(s));
  }
  const auto report = keypose::beat::summarize(std::move(scores), f.group_by_prefix);
  emit(f.format == "json" ? keypose::beat::to_json(report) : keypose::beat::to_table(report),
       f.out);
  return kExitOk;
}

int run_beats(const BeatsFlags& f) {
  const keypose::beat::TrackOptions track = f.track_options();
  track.validate();
  if (!f.eval.empty()) return run_eval(f, track);
  if (f.from_beats) throw keypose::OptionError("--from-beats: only with --eval ANNOTATIONS");
  if (f.group_by_prefix)
    throw keypose::OptionError("--group-by-prefix: only with --eval ANNOTATIONS");
  if (f.format == "table") {
    throw keypose::OptionError("--format: table only with --eval; use lines, tsv or json");
  }
  if (f.inputs.size() != 1) {
    throw keypose::OptionError("AUDIO: give one audio file (several only with --eval), got " +
                               std::to_string(f.inputs.size()));
  }
  const auto r = keypose::beat::track_file(f.inputs.front(), track);
  print_warnings(r, "");
  std::string text;
  if (f.format == "tsv") {
    text = keypose::beat::to_sonic_visualiser_tsv(r);
  } else if (f.format == "json") {
    text = keypose::beat::to_json(r, track.mode);
  } else {
    text = keypose::beat::to_lines(r);
  }
  emit(text, f.out);
  return kExitOk;
}

int run_demo(const std::string& out_dir, const keypose::demo::DemoOptions& demo_options,
             const AnalyzeFlags& flags) {
  require_out(out_dir);
  demo_options.validate();
  const AnalyzeOptions base = flags.options();
  base.validate();
  const fs::path input = fs::path(out_dir) / "input";
  std::printf("demo     writing a synthetic dance and its song to %s\n", input.string().c_str());
  keypose::demo::Truth truth = keypose::demo::write_demo_dance(input.string(), demo_options);
  const fs::path student = fs::path(out_dir) / "student";
  std::printf(
      "demo     writing a second performance (another body, known timing and pose errors) to %s\n",
      student.string().c_str());
  truth.student = keypose::demo::write_demo_student(student.string(), demo_options, truth);
  keypose::pipeline::Inputs in = keypose::pipeline::load_inputs(input.string(), base);
  const AnalyzeOptions o = finish_options(flags, in.clip);
  const double rate = in.clip.rate_hz();
  const auto result = keypose::pipeline::analyze(std::move(in.clip), o, std::move(in.song));
  keypose::report::write_analysis(result, out_dir,
                                  {{"truth.json", keypose::demo::truth_to_json(truth, rate)}},
                                  flags.outputs());
  print_summary(result, out_dir);
  std::vector<std::size_t> found;
  for (const auto& k : result.keyposes.keyposes) found.push_back(k.frame);
  const auto s = keypose::demo::score_frames(truth.keypose_frames, found, 1);
  std::printf("truth    tempo %.1f BPM; %zu true keyposes, %zu found, %zu matched within ±1 frame: "
              "precision %.3f, recall %.3f\n",
              truth.tempo_bpm, s.truth, s.detected, s.matched, s.precision, s.recall);
  {
    // The recovered classes against the true poses, over the keyposes found within ±1 frame of
    // a true one.
    std::vector<std::size_t> true_class, found_class;
    for (std::size_t i = 0; i < found.size(); ++i) {
      for (std::size_t j = 0; j < truth.keypose_frames.size(); ++j) {
        const std::size_t t = truth.keypose_frames[j];
        if ((found[i] > t ? found[i] - t : t - found[i]) <= 1) {
          true_class.push_back(truth.keypose_poses[j]);
          found_class.push_back(result.vocabulary.sequence[i]);
          break;
        }
      }
    }
    if (true_class.size() >= 2) {
      std::printf("truth    vocabulary: %zu true poses, %zu classes found; adjusted Rand index %.3f over %zu "
                  "matched keyposes\n",
                  std::set<std::size_t>(truth.keypose_poses.begin(), truth.keypose_poses.end()).size(), result.vocabulary.classes.size(),
                  keypose::vocab::adjusted_rand_index(true_class, found_class), true_class.size());
    }
  }
  if (truth.song_offset_error_s != 0.0 || truth.song_drift != 0.0) {
    const keypose::sync::Alignment& u = result.sync.used;
    std::printf("truth    sync: offset %.3f s (found %.3f s, %+.1f ms), clock ratio %.6f (found %.6f, "
                "%+.0f ppm)\n",
                truth.true_offset_s, u.offset_s, 1000.0 * (u.offset_s - truth.true_offset_s),
                truth.true_rate_ratio, u.rate_ratio, (u.rate_ratio - truth.true_rate_ratio) * 1e6);
  }
  print_report_path(out_dir, flags);
  return kExitOk;
}

// `keypose vocabulary OUT_A OUT_B …`: one shared vocabulary of analysed dances (docs/method.md §8).
struct VocabularyFlags {
  std::vector<std::string> analyses;
  std::string out;
  std::size_t classes = 0;
  void add_to(CLI::App& cmd) {
    cmd.add_option("ANALYSIS_DIR", analyses, "Folders written by `keypose analyze` (or batch items)")->required();
    cmd.add_option("--out", out,
                   "Write the shared vocabulary as JSON: a FILE, or a folder (DIR/vocabulary.json); "
                   "default: only the text summary");
    cmd.add_option("--classes", classes, "Number of pose classes (0 = chosen from the data)")
        ->check(whole_number(0, kAnyCount, "0 or a whole number up to the keyposes", "0|K"))
        ->capture_default_str();
  }
};

int run_vocabulary(const VocabularyFlags& f) {
  keypose::vocab::Options options;
  options.classes = f.classes;
  options.validate();
  std::vector<keypose::vocab::Dance> dances;
  for (const auto& dir : f.analyses) dances.push_back(keypose::vocab::read_analysis(dir));
  const keypose::vocab::Shared s = keypose::vocab::build_shared(dances, options);
  const std::string written = f.out.empty() ? std::string() : keypose::vocab::write_shared(s, f.out);
  const keypose::vocab::Result& v = s.vocabulary;
  std::printf("vocab    %s over %s of %s, %s in common (chosen by %s; silhouette %.2f)\n",
              count_of(v.classes.size(), "pose class", "pose classes").c_str(),
              count_of(v.sequence.size(), "keypose").c_str(), count_of(s.dances.size(), "dance").c_str(),
              count_of(s.markers.size(), "marker").c_str(), v.chosen_by.c_str(), v.silhouette);
  for (const auto& c : v.classes) {
    std::printf("  %-4s %3zu %-7s, spread %3.0f mm, exemplar %s keypose %zu\n", c.label.c_str(), c.members.size(),
                c.members.size() == 1 ? "member" : "members", 1000.0 * c.spread_m, s.dances[s.dance_of[c.medoid]].name.c_str(), s.index_in_dance[c.medoid]);
  }
  for (const auto& d : s.dances) {
    std::string missed;
    for (std::size_t c : d.missed) missed += (missed.empty() ? "" : " ") + keypose::vocab::class_label(c);
    std::printf("dance    %s: %s, %zu of %zu classes hit%s%s; scale ×%.3f\n", d.name.c_str(),
                count_of(d.keyposes, "keypose").c_str(), d.hit.size(), v.classes.size(),
                missed.empty() ? "" : ", missed ", missed.c_str(), d.scale);
    std::printf("         %s\n", d.pattern.text.c_str());
  }
  for (const auto& w : s.warnings) std::printf("warning  %s\n", w.c_str());
  for (const auto& w : v.warnings) std::printf("warning  %s\n", w.c_str());
  if (!written.empty()) std::printf("results  %s\n", written.c_str());
  return kExitOk;
}

int run_info(const std::string& path, const ReadFlags& flags) {
  const keypose::motion::RawMotion raw = keypose::io::read_motion(path, flags.options());
  const std::string json = keypose::io::describe_json(raw);
  std::fwrite(json.data(), 1, json.size(), stdout);
  return kExitOk;
}

struct ConvertFlags {
  ReadFlags read;
  bool y_up = false;
  std::string up_axis;  // with --y-up: the file's up axis; "" = the file's, checked against the data
};

// BVH out: the hierarchy is written as it is (from a .bvh, or built from an .amc's skeleton).
int run_convert_bvh(const std::string& in, const std::string& out, const ConvertFlags& flags) {
  if (flags.y_up) {
    throw keypose::OptionError("--y-up: a BVH is written with its hierarchy as it is; --y-up turns "
                               "point outputs (.trc, .c3d, .csv)");
  }
  std::error_code ec;
  if (std::filesystem::exists(in, ec)) {
    const keypose::io::MotionFormat format = keypose::io::detect_format(in);
    if (format != keypose::io::MotionFormat::bvh && format != keypose::io::MotionFormat::amc &&
        !keypose::io::is_animation_format(format)) {
      throw keypose::InputError(out + ": cannot write BVH from " + in + ": a " +
                                keypose::io::to_string(format) +
                                " motion holds points, not a skeleton hierarchy (BVH is written "
                                "from a .bvh, an .amc with its .asf, an .fbx, .gltf, .glb or .dae)");
    }
  }
  const keypose::io::BvhDocument doc = keypose::io::read_as_bvh(in, flags.read.options());
  keypose::io::write_bvh(out, doc);
  for (const auto& w : doc.warnings) std::fprintf(stderr, "keypose convert: warning: %s\n", w.c_str());
  std::size_t joints = 0;
  for (const auto& j : doc.joints) joints += j.end_site ? 0 : 1;
  std::printf("wrote    %s: %s at %g Hz, %s, %s per frame, from %s\n", out.c_str(),
              count_of(doc.frames, "frame").c_str(), doc.rate_hz(), count_of(joints, "joint").c_str(),
              count_of(doc.channel_count(), "channel").c_str(), in.c_str());
  return kExitOk;
}

int run_convert(const std::string& in, const std::string& out, const ConvertFlags& flags) {
  std::string ext = std::filesystem::path(out).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".bvh") return run_convert_bvh(in, out, flags);
  keypose::motion::RawMotion raw = keypose::io::read_motion(in, flags.read.options());
  std::string turned;
  if (flags.y_up) {
    std::optional<keypose::motion::UpAxis> option;
    if (!flags.up_axis.empty()) option = keypose::motion::parse_up_axis(flags.up_axis);
    const keypose::motion::UpAxis up = keypose::motion::choose_up_axis(raw, option, raw.warnings);
    keypose::motion::turn_to_y_up(raw, up);
    turned = std::string(", turned from ") + keypose::motion::to_string(up) + " up to y up";
  }
  std::vector<std::string> warnings = raw.warnings;
  for (auto& w : keypose::io::write_motion(out, raw)) warnings.push_back(std::move(w));
  for (const auto& w : warnings) std::fprintf(stderr, "keypose convert: warning: %s\n", w.c_str());
  std::printf("wrote    %s: %s at %g Hz, %s, %s, %s up%s, from %s\n", out.c_str(),
              count_of(raw.frames, "frame").c_str(), raw.rate_hz, count_of(raw.names.size(), "point").c_str(),
              keypose::motion::to_string(raw.unit),
              keypose::motion::to_string(raw.up_axis), turned.c_str(), in.c_str());
  return kExitOk;
}

struct StudyCreateFlags {
  std::vector<std::string> analyses;
  keypose::study::CreateOptions options;
  std::string conditions = "keypose,uniform";
  std::vector<std::string> tracks;  // ID=FILE
  std::uint64_t seed = 0;
  bool seed_given = false;

  void add_to(CLI::App& cmd) {
    cmd.add_option("ANALYSIS_DIR", analyses, "Folders written by `keypose analyze` (their report.html)")
        ->required();
    cmd.add_option("--out", options.out, "STUDY.json to write (dances/ is written beside it)")->required();
    cmd.add_option("--question", options.question, "The question each trial asks")->capture_default_str();
    cmd.add_option("--instructions", options.instructions, "Text shown before the first trial");
    cmd.add_option("--trials", options.trials,
                   "Trials per participant (0 = every dance once; more = again with sides swapped)")
        ->check(whole_number(0, keypose::study::kMaxTrialsPerParticipant,
                             "0 (every dance once) or a whole number up to " +
                                 std::to_string(keypose::study::kMaxTrialsPerParticipant),
                             "0.." + std::to_string(keypose::study::kMaxTrialsPerParticipant)))
        ->capture_default_str();
    cmd.add_option("--seed", seed, "Randomisation seed (default: random; recorded in STUDY.json)")
        ->check(whole_number(0, kAnyCount, "a whole number from 0 to 2^64 − 1", "≥0"))
        ->each([this](const std::string&) { seed_given = true; });
    cmd.add_option("--conditions", conditions, "The two tracks compared, A,B (ids of player tracks)")
        ->capture_default_str();
    cmd.add_option("--track", tracks,
                   "ID=FILE: an extra track from a motion file ({name} = the analysis folder's name)");
    cmd.add_flag("--force", options.force, "Replace an existing STUDY.json (a new study id)");
  }

  keypose::study::CreateOptions finish() const {
    keypose::study::CreateOptions o = options;
    const std::vector<std::string> c = keypose::pipeline::split_names(conditions);
    if (c.size() != 2) {
      throw keypose::OptionError("--conditions: expected two track ids A,B, got \"" + conditions + "\"");
    }
    o.conditions = {c[0], c[1]};
    if (seed_given) o.seed = seed;
    for (const auto& t : tracks) {
      const std::size_t eq = t.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == t.size()) {
        throw keypose::OptionError("--track: expected ID=FILE, got \"" + t + "\"");
      }
      o.extra_tracks.emplace_back(t.substr(0, eq), t.substr(eq + 1));
    }
    return o;
  }
};

int run_study_create(const StudyCreateFlags& flags) {
  const keypose::study::CreateOptions o = flags.finish();
  o.validate();
  const keypose::study::Study s = keypose::study::create_study(flags.analyses, o);
  std::printf("study    %s: %zu dances, %s vs %s, %zu trials per participant, seed %llu\n",
              s.path.c_str(), s.dances.size(), s.conditions[0].c_str(), s.conditions[1].c_str(),
              s.trials_per_participant, static_cast<unsigned long long>(s.randomisation.seed));
  for (const auto& d : s.dances) std::printf("  %-4s %s\n", d.id.c_str(), d.analysis.c_str());
  return kExitOk;
}

struct StudyResultsFlags {
  std::string db;
  std::string study;
  std::string csv;
  std::string format = "text";
  std::string condition;

  void add_to(CLI::App& cmd) {
    cmd.add_option("--db", db, "The votes (SQLite, as `keypose study serve` writes them)")
        ->required()
        ->check(CLI::ExistingFile);
    cmd.add_option("--study", study, "STUDY.json: the conditions in its order and the dances' names");
    cmd.add_option("--condition", condition,
                   "The condition whose preference is counted (default: the study's first; without "
                   "--study: keypose if voted on, else the first by name)");
    cmd.add_option("--csv", csv, "Also write every raw vote to this CSV file");
    cmd.add_option("--format", format, "text | json")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  }
};

int run_study_results(const StudyResultsFlags& flags) {
  namespace st = keypose::study;
  const std::string id = st::Store::study_id_of(flags.db);
  const st::Store store(flags.db, id, st::OpenMode::existing);
  const std::vector<st::Vote> votes = store.all_votes();
  std::vector<std::string> conditions;
  std::vector<st::DanceLabel> dances;
  if (!flags.study.empty()) {
    const st::Study s = st::read_study(flags.study);
    if (s.id != id) {
      throw keypose::InputError(flags.db + ": holds the votes of study " + id + ", not of " + flags.study +
                                " (study " + s.id + ")");
    }
    conditions = {s.conditions[0], s.conditions[1]};
    for (const auto& d : s.dances) dances.push_back({d.id, d.name});
  } else {
    for (const auto& v : votes) {
      for (const std::string& c : {v.condition_a, v.condition_b}) {
        if (std::find(conditions.begin(), conditions.end(), c) == conditions.end()) conditions.push_back(c);
      }
    }
    std::sort(conditions.begin(), conditions.end(), [](const std::string& a, const std::string& b) {
      if ((a == "keypose") != (b == "keypose")) return a == "keypose";
      return a < b;
    });
    if (conditions.empty()) conditions = {"keypose", "uniform"};  // no votes yet: an empty table
  }
  if (!flags.condition.empty()) {
    const auto it = std::find(conditions.begin(), conditions.end(), flags.condition);
    if (it == conditions.end()) {
      throw keypose::OptionError("--condition: \"" + flags.condition + "\" is not a condition of the study");
    }
    std::iter_swap(conditions.begin(), it);
  }
  const st::Summary summary = st::summarise(votes, conditions, dances);
  if (!flags.csv.empty()) keypose::report::write_file(flags.csv, st::votes_csv(votes));
  const std::string text = flags.format == "json" ? st::results_json(summary) : st::results_text(summary);
  std::fwrite(text.data(), 1, text.size(), stdout);
  if (!flags.csv.empty()) std::fprintf(stderr, "votes    %zu written to %s\n", votes.size(), flags.csv.c_str());
  return kExitOk;
}

struct StudyServeFlags {
  std::string study;
  std::string db;
  keypose::study::ServeOptions options;

  void add_to(CLI::App& cmd) {
    cmd.add_option("STUDY", study, "STUDY.json (written by `keypose study create`)")->required()->check(CLI::ExistingFile);
    cmd.add_option("--db", db, "The votes (SQLite; created when missing)")->required();
    cmd.add_option("--host", options.host, "Address to bind (loopback unless told otherwise)")->capture_default_str();
    cmd.add_option("--port", options.port, "Port (0 = any free port)")
        ->check(whole_number(0, 65535, "a port number from 0 to 65535 (0 = any free port)", "0..65535"))
        ->capture_default_str();
    cmd.add_option("--admin-token", options.admin_token,
                   "Token of the admin page /admin?token=… (default: random, printed; ≥ 16 characters)");
  }
};

std::atomic<bool> g_stop_serving{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_stop_signal(int /*signal*/) { g_stop_serving.store(true); }

int run_study_serve(const StudyServeFlags& flags) {
  namespace st = keypose::study;
  flags.options.validate();
  const st::Study s = st::read_study(flags.study);
  st::Store store(flags.db, s.id);
  st::Server server(s, store, flags.options);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGPIPE, SIG_IGN);  // a participant's closed connection is an error to handle, not death
  server.start();
  const std::string host = flags.options.host.find(':') != std::string::npos ? "[" + flags.options.host + "]"
                                                                              : flags.options.host;
  std::printf("study    %s: %zu dances, %zu trials per participant; votes in %s\n", s.path.c_str(),
              s.dances.size(), s.trials_per_participant, flags.db.c_str());
  std::printf("serving  http://%s:%d/\n", host.c_str(), server.port());
  std::printf("admin    http://%s:%d/admin?token=%s\n", host.c_str(), server.port(), server.admin_token().c_str());
  std::printf("(Ctrl-C or SIGTERM stops; every acknowledged vote is already in the database)\n");
  std::fflush(stdout);
  while (!g_stop_serving.load()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  server.stop();
  const keypose::study::Progress p = store.progress();
  std::printf("stopped  %lld participants, %lld votes\n", static_cast<long long>(p.participants),
              static_cast<long long>(p.votes));
  return kExitOk;
}

// Options of `batch`: the analysis and report options are analyze's (AnalyzeFlags).
struct BatchFlags {
  std::string input;
  std::string out;
  std::size_t jobs = std::max(1U, std::thread::hardware_concurrency());
  bool force = false;
  bool quiet = false;
  bool list = false;
  bool no_recursive = false;
  std::string manifest_out;
  std::size_t item = 0;  // 1-based; 0 = every item
  std::vector<std::string> merge;
  bool vocabulary = false;
  AnalyzeFlags analyze;

  void add_to(CLI::App& cmd) {
    cmd.add_option("INPUT", input,
                   "A folder (dance folders and motion files with their songs, found by the pairing rule) or a "
                   "CSV manifest (name,motion,audio[,audio_offset_s,rate_hz,asf]); docs/batch.md");
    cmd.add_option("--out", out, "Output folder: <name>/ per item, summary.csv, summary.json, corpus.html")
        ->required();
    cmd.add_option("--jobs,-j", jobs, "Items analysed at once (threads, ≥ 1); default: the number of cores")
        ->capture_default_str()
        ->check(whole_number(1, kAnyCount, "a whole number ≥ 1", "≥1"));
    cmd.add_flag("--force", force, "Rerun items finished by an earlier run with the same inputs and options");
    cmd.add_flag("--quiet,-q", quiet, "No progress on stderr");
    cmd.add_flag("--list,--dry-run", list,
                 "Print the items (name, state, motion, song) and what a run would do; run nothing");
    cmd.add_flag("--no-recursive", no_recursive, "Discovery: do not descend into sub-folders of INPUT");
    cmd.add_flag("--vocabulary", vocabulary,
                 "Also one pose vocabulary shared by the items analysed (as `keypose vocabulary` over "
                 "OUT/<name>/ of each): OUT/vocabulary.json");
    cmd.add_option("--manifest-out", manifest_out,
                   "Write the items as a manifest (one item per line, for GNU parallel or a Slurm array with "
                   "--item) and run nothing");
    cmd.add_option("--item", item,
                   "Run only item K (1-based, in the order of --list / the manifest) into --out; no summary "
                   "(gather with --merge)")
        ->check(whole_number(1, kAnyCount, "a whole number ≥ 1 (an item number of --list)", "≥1"));
    cmd.add_option("--merge", merge,
                   "Merge the item folders of these batch output folders into --out's summary.csv, "
                   "summary.json and corpus.html; analyse nothing")
        ->expected(1, -1);
    analyze.add_to(cmd, true);
    cmd.footer(
        "Exit code: 0 every item ok; 2 some item failed (each is in the summary with its error); 1 usage.\n"
        "Examples:\n"
        "  keypose batch data/dance --out runs/all --jobs 2\n"
        "  keypose batch data/dance --out runs/all --manifest-out items.csv\n"
        "  parallel keypose batch items.csv --out runs/all --item {} --quiet ::: $(seq 1 40)\n"
        "  sbatch --array=1-40 --wrap 'keypose batch items.csv --out runs/all --item $SLURM_ARRAY_TASK_ID'\n"
        "  keypose batch --merge runs/all --out runs/all");
  }
};

void print_batch_end(const std::vector<keypose::batch::ItemRecord>& records, const std::string& out_dir,
                     bool with_summary) {
  const keypose::batch::Corpus c = keypose::batch::aggregate(records);
  std::printf("batch    %s: %zu ok (%zu finished earlier), %zu failed\n", count_of(c.items, "item").c_str(), c.ok,
              c.resumed, c.failed);
  for (const auto& r : records) {
    if (r.status != "ok") std::printf("failed   %s: %s\n", r.name.c_str(), r.error.c_str());
  }
  const fs::path dir = fs::absolute(fs::path(out_dir)).lexically_normal();
  if (with_summary) {
    std::printf("summary  %s\n", (dir / "summary.csv").string().c_str());
    std::printf("summary  %s\n", (dir / "summary.json").string().c_str());
    std::printf("corpus   %s\n", (dir / "corpus.html").string().c_str());
  } else {
    std::printf("results  %s (gather: keypose batch --merge %s --out %s)\n", dir.string().c_str(),
                dir.string().c_str(), dir.string().c_str());
  }
}

// `batch --vocabulary`: the shared vocabulary of the items that were analysed; a vocabulary that
// cannot be built (no keyposes anywhere, no common markers) is said, not an error of the batch.
void batch_vocabulary(const std::vector<keypose::batch::ItemRecord>& records, const BatchFlags& f) {
  std::vector<keypose::vocab::Dance> dances;
  for (const auto& r : records) {
    if (r.status == "ok") dances.push_back(keypose::vocab::read_analysis((fs::path(f.out) / r.name).string()));
  }
  try {
    keypose::vocab::Options options;
    options.classes = f.analyze.s.classes;
    const keypose::vocab::Shared s = keypose::vocab::build_shared(dances, options);
    const std::string path = keypose::vocab::write_shared(s, (fs::path(f.out) / "vocabulary.json").string());
    std::printf("vocab    %s over %s of %s: %s\n", count_of(s.vocabulary.classes.size(), "pose class", "pose classes").c_str(),
                count_of(s.vocabulary.sequence.size(), "keypose").c_str(), count_of(dances.size(), "dance").c_str(),
                path.c_str());
  } catch (const keypose::InputError& e) {
    std::fprintf(stderr, "keypose batch: no shared vocabulary: %s\n", e.what());
  } catch (const keypose::OptionError& e) {
    std::fprintf(stderr, "keypose batch: no shared vocabulary: %s\n", e.what());
  }
}

int run_batch(const BatchFlags& f) {
  namespace kb = keypose::batch;
  if (!f.merge.empty()) {
    if (!f.input.empty()) throw keypose::OptionError("--merge: give the folders to merge, not an INPUT");
    const auto records = kb::collect(f.merge);
    kb::write_summary(records, f.out);
    print_batch_end(records, f.out, true);
    return std::all_of(records.begin(), records.end(), [](const kb::ItemRecord& r) { return r.status == "ok"; })
               ? kExitOk
               : kExitInput;
  }
  if (f.input.empty()) throw keypose::OptionError("INPUT: a folder or a manifest is needed (or --merge DIR…)");
  std::error_code ec;
  std::vector<kb::Item> items;
  std::size_t skipped = 0;  // entries discovery passed over, named on stderr
  if (fs::is_directory(f.input, ec)) {
    kb::DiscoverOptions d;
    d.exclude.push_back(f.out);
    d.recursive = !f.no_recursive;
    kb::Discovery found = kb::discover_items(f.input, d);
    items = std::move(found.items);
    skipped = found.skipped.size();
    // What discovery passed over (links that loop, repeat or lead nowhere), even with --quiet:
    // an item missing from the run is never silent.
    for (const auto& s : found.skipped) {
      std::fprintf(stderr, "keypose batch: skipped %s: %s\n", s.path.c_str(), s.reason.c_str());
    }
  } else {
    items = kb::read_manifest(f.input);
  }
  if (!f.manifest_out.empty()) {
    keypose::report::write_file(f.manifest_out, kb::manifest_csv(items));
    std::printf("manifest %s: %s (run one with --item K, K = 1..%zu)\n", f.manifest_out.c_str(),
                count_of(items.size(), "item").c_str(),
                items.size());
    return kExitOk;
  }
  kb::RunOptions o;
  o.out_dir = f.out;
  o.jobs = f.jobs;
  o.force = f.force;
  o.settings = f.analyze.settings();
  o.outputs = f.analyze.outputs();
  if (f.item != 0) {
    if (f.item > items.size()) {
      throw keypose::OptionError("--item: " + std::to_string(f.item) + " is outside 1.." + std::to_string(items.size()));
    }
    items = {items[f.item - 1]};
  }
  if (f.list) {
    for (std::size_t i = 0; i < items.size(); ++i) {
      const kb::Item& it = items[i];
      const kb::ItemState st = kb::item_state(it, o);
      const bool skip = !f.force && st == kb::ItemState::finished;
      // The song a run would use: the item's, else --audio, else the one a dance folder holds.
      std::string song = !it.audio.empty() ? it.audio : o.settings.audio;
      if (song.empty() && keypose::io::is_dance_folder(it.motion)) song = keypose::io::dance_folder_song(it.motion);
      std::printf("%zu\t%s\t%s\t%s\t%s\t%s\n", f.item != 0 ? f.item : i + 1, it.name.c_str(), kb::to_string(st),
                  skip ? "skip" : "run", it.motion.c_str(), song.empty() ? "-" : song.c_str());
    }
    return kExitOk;
  }
  if (items.empty()) {
    throw keypose::InputError(
        f.input + ": no items found (" +
        (skipped > 0 ? count_of(skipped, "entry", "entries") + " skipped, named above; "
                     : std::string()) +
        "docs/batch.md: discovery rules)");
  }
  std::optional<kb::Progress> progress;  // none with --quiet
  if (!f.quiet) {
    progress.emplace(stderr, ::isatty(::fileno(stderr)) != 0, items.size());
    o.on_item = [&progress](const kb::ItemRecord& r) { progress->item_done(r); };
  }
  const auto records = kb::run(items, o);
  if (progress) progress->finish();
  const bool whole = f.item == 0;
  if (whole) kb::write_summary(records, f.out);
  print_batch_end(records, f.out, whole);
  if (f.vocabulary && whole) batch_vocabulary(records, f);
  return std::all_of(records.begin(), records.end(), [](const kb::ItemRecord& r) { return r.status == "ok"; })
             ? kExitOk
             : kExitInput;
}

// The library names an option by its field ("window_s: must be in (0, 1] s, got 2"); the user
// typed the long option: "--window-s: …". A field whose option is spelt otherwise has an alias.
struct RetimeFlags {
  std::string input;
  std::string out;
  keypose::retime::Options options;
  long start_beat = 0;
  bool start_beat_given = false;
  AnalyzeFlags analysis;

  void add_to(CLI::App& cmd) {
    cmd.add_option("INPUT", input,
                   "The dance: a motion with its song (a dance folder, .c3d, .bvh, .amc, .trc, .csv, .fbx, .gltf, .glb, .dae; --audio "
                   "for the song of a file) or a folder written by `keypose analyze`")
        ->required();
    auto* to = cmd.add_option("--to", options.to_song, "The new song (WAV, FLAC, OGG, MP3)");
    cmd.add_option("--tempo-bpm", options.tempo_bpm,
                   "No song: beats at this tempo (30 to 300 BPM); the demo's groove at it is written as "
                   "DIR/song.wav")
        ->check(finite_number(true, "a tempo from 30 to 300 BPM"))
        ->excludes(to);
    cmd.add_option("--out", out, "Output folder: motion, analysis/, retime.json (written all or nothing)")
        ->required();
    cmd.add_option("--start-beat", start_beat,
                   "The beat of the new song (0 = its first) on which the dance's first beat lands; "
                   "default: the one nearest where it played in its own song")
        ->check(whole_number(0, static_cast<std::uint64_t>(std::numeric_limits<long>::max()),
                             "a beat of the new song: 0 (its first) or later", "≥0"))
        ->each([this](const std::string&) { start_beat_given = true; });
    cmd.add_flag("--truncate", options.truncate,
                 "A new song with fewer beats than the dance: cut the dance after its last beat "
                 "(default: refuse)");
    cmd.add_option("--out-rate-hz", options.rate_hz,
                   "Frame rate of the retimed motion (1 to 1000 Hz; 0 = the input's; a dance folder: 25)")
        ->capture_default_str();
    analysis.add_to(cmd, true);
  }
};

struct CompareFlags {
  std::string ref;
  std::string other;
  std::string out;
  std::string ref_audio;
  std::string other_audio;
  std::string align = "auto";
  keypose::compare::Options options;

  void add_to(CLI::App& cmd) {
    cmd.add_option("REF", ref,
                   "The reference (a master): a folder written by `keypose analyze`, a dance "
                   "folder, or a motion "
                   "file with --ref-audio")
        ->required();
    cmd.add_option("OTHER", other,
                   "The other performance (a student), as REF (--other-audio for a file)")
        ->required();
    cmd.add_option("--out", out,
                   "Output folder: compare.json, compare.html (written all or nothing)")
        ->required();
    cmd.add_option("--ref-audio", ref_audio, "REF's song, when REF is a motion file");
    cmd.add_option("--other-audio", other_audio, "OTHER's song, when OTHER is a motion file");
    cmd.add_option("--align", align,
                   "REF time onto OTHER's: auto (beats when both dances are beat-locked, else "
                   "DTW), beats, dtw")
        ->capture_default_str();
    cmd.add_option("--dtw-band-s", options.dtw_band_s,
                   "DTW: the Sakoe-Chiba band's half-width (1 to 120 s)")
        ->capture_default_str();
  }
};

int run_compare(CompareFlags& f) {
  require_out(f.out);
  f.options.align = keypose::compare::parse_align_mode(f.align);
  f.options.ref_analysis.audio = f.ref_audio;
  f.options.other_analysis.audio = f.other_audio;
  f.options.validate();
  const keypose::compare::Result r = keypose::compare::compare(f.ref, f.other, f.options);
  for (const auto& w : r.warnings)
    std::fprintf(stderr, "keypose compare: warning: %s\n", w.c_str());
  keypose::compare::write_compare(r, f.out);
  const auto& s = r.summary;
  const auto& n = r.normalisation;
  std::printf(
      "points   %zu matched by name (%zu of REF's and %zu of OTHER's dropped); OTHER scaled by "
      "%.4f (%s)\n",
      n.points.size(), n.dropped_ref.size(), n.dropped_other.size(), n.body_scale,
      n.scale_from.c_str());
  std::printf("aligned  by %s: %s\n", r.alignment.method.c_str(), r.alignment.reason.c_str());
  // Rounded before printing, so that −0.3 ms reads "+0 ms", not "-0 ms".
  const auto ms = [](double v_s) { return std::round(1000.0 * v_s) + 0.0; };
  char timing[96] = "no timing (no keypose hit)";
  if (std::isfinite(s.mean_offset_s)) {
    std::snprintf(timing, sizeof timing, "offset %+.0f ms mean, %.0f ms spread", ms(s.mean_offset_s),
                  std::isfinite(s.sd_offset_s) ? ms(s.sd_offset_s) : 0.0);
  }
  char pose[64] = "no pose error (no keypose hit)";
  if (std::isfinite(s.mean_pose_error_m)) {
    std::snprintf(pose, sizeof pose, "pose error %.0f mm mean", 1000.0 * s.mean_pose_error_m);
  }
  std::printf("keyposes %zu of %zu hit; %s; %s\n", s.hits, s.keyposes, timing, pose);
  std::printf("score    %.0f / 100 (%s)\n", s.score, s.grade.c_str());
  std::printf("wrote    %s/compare.json, %s/compare.html\n", f.out.c_str(), f.out.c_str());
  return kExitOk;
}

int run_retime(RetimeFlags& f) {
  require_out(f.out);
  f.options.analysis = f.analysis.settings();
  if (f.start_beat_given) f.options.start_beat = f.start_beat;
  const keypose::retime::Result r = keypose::retime::retime(f.input, f.options);
  for (const auto& w : r.warnings) std::fprintf(stderr, "keypose retime: warning: %s\n", w.c_str());
  keypose::pipeline::AnalyzeSettings after = f.options.analysis;
  const auto w = keypose::retime::write_retime(r, f.out, after, f.analysis.outputs());
  std::printf("tempo    %.1f -> %.1f BPM (ratio %.3f, %s level), the dance's first beat on beat %ld\n",
              r.tempo_bpm_source, r.tempo_bpm_target, r.tempo_ratio, r.beat_level.c_str(), r.start_beat);
  std::printf("wrote    %s: %s at %g Hz, from song time %.3f s\n", w.motion.c_str(),
              count_of(r.motion.frames, "frame").c_str(), r.rate_hz, r.audio_offset_s);
  std::printf("song     %s\n", w.song.c_str());
  print_summary(w.result, w.analysis);
  if (f.analysis.report == "html") {
    std::printf("report   %s\n", (fs::path(w.analysis) / "report.html").string().c_str());
  }
  std::printf("map      %s\n", w.retime_json.c_str());
  return kExitOk;
}

std::string named_as_option(const CLI::App& command, const std::string& message) {
  static const std::pair<std::string_view, std::string_view> kAliases[] = {
      {"asf_path", "--asf"}, {"skip_s", "--eval-skip-s"}, {"marker_noise_m", "--noise-m"}};
  const std::size_t colon = message.find(':');
  if (colon == std::string::npos || colon == 0) return message;
  const std::string field = message.substr(0, colon);
  if (field.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos) return message;
  std::string flag = "--" + field;
  std::replace(flag.begin(), flag.end(), '_', '-');
  for (const auto& [from, to] : kAliases) {
    if (field == from) flag = to;
  }
  if (command.get_option_no_throw(flag) == nullptr) return message;
  return flag + message.substr(colon);
}

}  // namespace

static int run(int argc, char** argv) {
  CLI::App app{"keypose — keyposes of a dance and a low-dimensional representation built from them"};
  app.set_version_flag("--version", std::string("keypose ") + keypose::version());
  app.require_subcommand(1);

  // analyze
  auto* analyze = app.add_subcommand(
      "analyze", "Find the keyposes of a dance and build its PCA representations");
  std::string motion_path, out_dir;
  AnalyzeFlags analyze_flags;
  analyze->add_option("MOTION", motion_path,
                      "A motion: dance folder (skeletons.json, config.json, audio.*), .c3d, .bvh, "
                      ".amc (+ .asf), .trc, .csv, .fbx, .gltf, .glb or .dae")
      ->required();
  analyze->add_option("--out", out_dir, "Output folder (created; files replaced all or nothing)")->required();
  analyze_flags.add_to(*analyze, true);

  // score
  auto* score = app.add_subcommand(
      "score", "Score how well a motion follows its music: the Beat Align Score in its FACT/AIST++ and "
               "Bailando definitions, beside the beat lock, the keypose evidence and how close the "
               "keyposes' pauses come to their beats");
  std::string score_path, score_format = "text", score_rate = "60";
  AnalyzeFlags score_flags;
  score->add_option("MOTION", score_path,
                    "A motion: dance folder (skeletons.json, config.json, audio.*), .c3d, .bvh, "
                    ".amc (+ .asf), .trc, .csv, .fbx, .gltf, .glb or .dae")
      ->required();
  score->add_option("--format", score_format, "Output: text | json")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  score->add_option("--score-rate", score_rate,
                    "Rate of the scores (Hz): 60 (AIST++'s, the positions resampled by a natural cubic "
                    "spline) | native (the motion's own rate) | another rate up to 1000")
      ->capture_default_str();
  score_flags.add_to(*score, true, false);

  // batch
  auto* batch = app.add_subcommand(
      "batch", "Analyse many dances: each into OUT/<name>/ in parallel, resumable, failures isolated; then "
               "OUT/summary.csv, summary.json and corpus.html (Table 1 over the corpus)");
  BatchFlags batch_flags;
  batch_flags.add_to(*batch);

  // beats
  auto* beats = app.add_subcommand(
      "beats",
      "Track the beats of a song (one time per line, TSV or JSON), or score the tracker against "
      "annotations (--eval)");
  BeatsFlags beats_flags;
  beats_flags.add_to(*beats);
  beats->footer(
      "Examples:\n"
      "  keypose beats song.wav                       beat times (s), one per line\n"
      "  keypose beats song.mp3 --format tsv --out song.beats.txt   Sonic Visualiser layer\n"
      "  keypose beats --eval song.beats song.wav     score against one annotation file\n"
      "  keypose beats --eval annotations/ data/*.wav --group-by-prefix --format json\n"
      "  keypose beats --eval annotations/ --from-beats other_tracker/*.txt");

  // info
  auto* info = app.add_subcommand(
      "info", "Describe a motion as stored, before preparation (JSON): format, frames, rate, markers, "
              "units, up axis, gaps per marker, warnings, format facts");
  std::string info_path;
  ReadFlags info_flags;
  info->add_option("MOTION", info_path, "A dance folder, .c3d, .bvh, .amc, .trc, .csv, .fbx, .gltf, .glb or .dae")->required();
  info_flags.add_to(*info);

  // convert
  auto* convert = app.add_subcommand(
      "convert", "Convert a motion by extension (.trc, .c3d, .csv): reads it raw and writes it raw");
  std::string convert_in, convert_out;
  ConvertFlags convert_flags;
  convert->add_option("IN", convert_in, "A dance folder, .c3d, .bvh, .amc, .trc, .csv, .fbx, .gltf, .glb or .dae")->required();
  convert->add_option("OUT", convert_out, "The file to write: .trc, .c3d, .csv, or .bvh from a .bvh, .amc, .fbx, .gltf, .glb or .dae (written all or nothing)")
      ->required();
  convert_flags.read.add_to(*convert);
  auto* y_up = convert->add_flag("--y-up", convert_flags.y_up,
                                 "Turn the motion so that its up axis points along +y (OpenSim expects "
                                 "y-up TRC)");
  convert
      ->add_option("--up-axis", convert_flags.up_axis,
                   "With --y-up: the file's up axis, x | y | z | -x | -y | -z; default: what the "
                   "file says, unless the data shows otherwise (as analyze decides)")
      ->check(CLI::IsMember({"x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z"}))
      ->needs(y_up);
  convert->footer(
      "What the file said is what is written: the same numbers, the same unit and the same axes.\n"
      "Nothing is prepared (no unit conversion, no gap filling, no filter): gaps stay gaps. Only\n"
      "--y-up changes the numbers, by a rotation. TRC and CSV do not record the up axis (readers\n"
      "assume y and `keypose analyze` checks it against the data); CSV names its unit in its\n"
      "columns (LFHD_x_mm). BVH is written from a .bvh (the same hierarchy, channels, values and\n"
      "Frame Time), an .amc with its .asf (docs/formats.md, \"AMC → BVH\") or an .fbx, .gltf, .glb\n"
      "or .dae (its skeleton and take, in centimetres with y up: docs/formats.md, \"Animation\n"
      "files\"), never from points. From an animation file the points are its joints in metres\n"
      "(read through assimp).");

  // compare
  auto* compare = app.add_subcommand(
      "compare",
      "One performance against another (a student against a master): keyposes hit, timing, "
      "pose difference by body part, a score (compare.json, compare.html)");
  CompareFlags compare_flags;
  compare_flags.add_to(*compare);

  // retime
  auto* retime = app.add_subcommand(
      "retime", "Move a dance onto other music, beat for beat: each keypose lands on its new beat "
                "(the motion, its analysis on the new song, retime.json)");
  RetimeFlags retime_flags;
  retime_flags.add_to(*retime);

  // vocabulary
  auto* vocabulary = app.add_subcommand(
      "vocabulary", "One pose vocabulary of several analysed dances of one choreography: shared pose "
                    "classes, which dancer hit which (markers matched by name, body size normalised)");
  VocabularyFlags vocabulary_flags;
  vocabulary_flags.add_to(*vocabulary);

  // demo
  auto* demo = app.add_subcommand(
      "demo", "Synthesise a dance with known keyposes and music to match, then analyse it");
  std::string demo_out;
  keypose::demo::DemoOptions demo_options;
  AnalyzeFlags demo_flags;
  demo->add_option("--out", demo_out, "Output folder: input/ (the dance), results, truth.json")->required();
  demo->add_option("--tempo-bpm", demo_options.tempo_bpm, "Tempo of the song")->capture_default_str();
  demo->add_option("--duration-s", demo_options.duration_s, "Length of the dance (s)")->capture_default_str();
  demo->add_option("--seed", demo_options.seed, "Random seed (noise, sway)")
      ->check(whole_number(0, kAnyCount, "a whole number from 0 to 2^64 − 1", "≥0"))
      ->capture_default_str();
  demo->add_option("--noise-m", demo_options.marker_noise_m, "Marker noise, standard deviation (m)")
      ->capture_default_str();
  demo->add_option("--beats-per-bar", demo_options.beats_per_bar, "Metre of the song: 3 (a waltz) or 4")
      ->capture_default_str();
  demo->add_flag("--eighth-accents", demo_options.eighth_accents,
                 "Accent every eighth note of the song alike: the music alone suggests double time");
  demo->add_option("--song-offset-error-s", demo_options.song_offset_error_s,
                   "Write the song this much late against the dance (s; negative: early): a sync "
                   "error for --sync auto to find")
      ->capture_default_str();
  demo->add_option("--song-drift", demo_options.song_drift,
                   "Write the song on a clock this much slow (0.008 = its beats 0.8 % longer; "
                   "negative: fast): a drift for --sync auto to find")
      ->capture_default_str();
  demo_flags.add_to(*demo, false);

  // study
  auto* study = app.add_subcommand(
      "study", "The paper's perceptual study for any dances: create it, serve it, summarise its votes");
  study->require_subcommand(1);
  auto* study_create = study->add_subcommand(
      "create", "Build a study (STUDY.json + dances/) from analysed dances: blind A/B trials beside the "
                "original, sides counterbalanced, order shuffled (seeded, recorded)");
  StudyCreateFlags study_create_flags;
  study_create_flags.add_to(*study_create);
  auto* study_results = study->add_subcommand(
      "results", "Summarise a study's votes: per dance and in total, the preference with its exact 95 % "
                 "interval and binomial test, and the side-bias check; --csv exports every vote");
  StudyResultsFlags study_results_flags;
  study_results_flags.add_to(*study_results);
  auto* study_serve = study->add_subcommand(
      "serve", "Run the study in the browser: a consent page, then each trial (A | original | B, blind, with "
               "the music) and a forced choice; votes in SQLite; an admin page shows progress");
  StudyServeFlags study_serve_flags;
  study_serve_flags.add_to(*study_serve);

  // A value CLI11 refuses reads as the library's refusals do: "keypose: bad option: --dim: …".
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    const std::string kind = e.get_name();
    const bool value = kind == "ValidationError" || kind == "ConversionError";
    return std::string("keypose: ") + (value ? "bad option: " : "") + e.what() +
           "\nRun with --help for more information.\n";
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  // The subcommand that runs (the deepest one parsed): library messages name its options.
  const CLI::App* running = &app;
  while (!running->get_subcommands().empty()) running = running->get_subcommands().front();

  try {
    if (*analyze) return run_analyze(motion_path, out_dir, analyze_flags);
    if (*score) return run_score(score_path, score_format, score_rate, score_flags);
    if (*batch) return run_batch(batch_flags);
    if (*beats) return run_beats(beats_flags);
    if (*info) return run_info(info_path, info_flags);
    if (*convert) return run_convert(convert_in, convert_out, convert_flags);
    if (*demo) return run_demo(demo_out, demo_options, demo_flags);
    if (*retime) return run_retime(retime_flags);
    if (*vocabulary) return run_vocabulary(vocabulary_flags);
    if (*compare) return run_compare(compare_flags);
    if (*study_create) return run_study_create(study_create_flags);
    if (*study_results) return run_study_results(study_results_flags);
    if (*study_serve) return run_study_serve(study_serve_flags);
  } catch (const keypose::OptionError& e) {
    std::fprintf(stderr, "keypose: bad option: %s\n", named_as_option(*running, e.what()).c_str());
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

int main(int argc, char** argv) {
  // Nothing escapes: even building the parser can fail (out of memory).
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "keypose: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "keypose: internal error\n");
  }
  return kExitInternal;
}
