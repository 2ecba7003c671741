#include "keypose/report/write.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <system_error>

#include "core/atomic_file_internal.hpp"
#include "core/text_internal.hpp"
#include "keypose/report/figures.hpp"
#include "keypose/error.hpp"

namespace keypose::report {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

std::string number(double value) { return detail::shortest(value); }

namespace {

// JSON numbers: NaN and infinities have no JSON form; they become null.
ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

ordered_json numbers(const std::vector<double>& v) {
  ordered_json a = ordered_json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

ordered_json lock_json(const sync::Lock& l) {
  return {{"beats_per_cycle", l.beats_per_cycle},
          {"lock", num(l.lock)},
          {"p_value", num(l.p_value)},
          {"cycles", l.cycles},
          {"effective_cycles", num(l.effective_cycles)}};
}

ordered_json phases_json(const sync::PhaseStats& s, double period_s) {
  return {{"n", s.n},
          {"resultant_length", num(s.resultant_length)},
          {"rayleigh_p", num(s.rayleigh_p)},
          {"mean_phase", num(s.mean_phase)},
          {"mean_phase_se", num(s.mean_phase_se)},
          {"mean_offset_ms", num(s.mean_phase * period_s * 1000.0)},
          {"histogram", s.histogram}};
}

ordered_json evidence_json(const keypose::Evidence& e) {
  return {{"beats", e.beats},
          {"hits", e.hits},
          {"observed_share", num(e.observed_share)},
          {"chance_share", num(e.chance_share)},
          {"p_value", num(e.p_value)},
          {"locked", e.locked},
          {"window_s", num(e.window_s)},
          {"centre_s", num(e.centre_s)}};
}

// result.json → sync (docs/output.md): the clock used and how it was found, and how strongly the
// motion follows the beats at it.
ordered_json sync_json(const pipeline::AnalyzeResult& r) {
  const sync::Result& s = r.sync;
  const sync::Measure& m = s.measure;
  const sync::Estimate& e = s.estimate;
  ordered_json bars = ordered_json::array();
  for (const sync::Lock& l : m.bars) bars.push_back(lock_json(l));
  ordered_json windows = ordered_json::array();
  for (const sync::Window& w : m.windows) {
    windows.push_back({{"start_s", num(w.start_s)},
                       {"end_s", num(w.end_s)},
                       {"lock_beat", num(w.beat.lock)},
                       {"lock_beat_p", num(w.beat.p_value)},
                       {"lock_bar", num(w.bar.lock)},
                       {"lock_bar_p", num(w.bar.p_value)},
                       {"candidates", w.candidates},
                       {"lag_ms", num(w.lag_s * 1000.0)}});
  }
  const double period = m.beat_period_s;
  return {
      {"mode", sync::to_string(s.mode)},
      {"applied", s.applied},
      {"offset_s", num(s.used.offset_s)},
      {"rate_ratio", num(s.used.rate_ratio)},
      {"drift_ppm", num((s.used.rate_ratio - 1.0) * 1e6)},
      {"given_offset_s", num(s.given.offset_s)},
      {"offset_change_ms", num((s.used.offset_s - s.given.offset_s) * 1000.0)},
      {"decision", s.decision},
      {"estimate",
       {{"basis", e.basis},
        {"offset_s", num(e.alignment.offset_s)},
        {"rate_ratio", num(e.alignment.rate_ratio)},
        {"drift_ppm", num((e.alignment.rate_ratio - 1.0) * 1e6)},
        {"offset_se_ms", num(e.offset_se_s * 1000.0)},
        {"drift_se_ppm", num(e.rate_ratio_se * 1e6)},
        {"beats_per_cycle", e.beats_per_cycle},
        {"grid_period_s", num(e.grid_period_s)},
        {"p_value", num(e.p_value)},
        {"statistic_given", num(e.statistic_given)},
        {"statistic", num(e.statistic)},
        {"offset_at_bound", e.offset_at_bound},
        {"drift_at_bound", e.drift_at_bound},
        {"evidence_given", evidence_json(s.evidence_given)},
        {"evidence_estimate", e.basis == "none" ? ordered_json(nullptr) : evidence_json(s.evidence_estimate)}}},
      {"beat_period_s", num(period)},
      {"lock_beat", num(m.beat.lock)},
      {"lock_beat_p", num(m.beat.p_value)},
      {"lock_bar", num(m.bar.lock)},
      {"lock_bar_p", num(m.bar.p_value)},
      {"beats_per_bar", m.bar.beats_per_cycle},
      {"locks", {{"beat", lock_json(m.beat)}, {"bars", bars}}},
      {"lead_lag_ms", num(m.lag_s * 1000.0)},
      {"pauses_beat", phases_json(m.pauses_beat, period)},
      {"pauses_bar", phases_json(m.pauses_bar, period * m.bar.beats_per_cycle)},
      {"windows", windows},
  };
}

ordered_json tempo_choice_json(const sync::LevelChoice& c) {
  ordered_json levels = ordered_json::array();
  for (const sync::Level& l : c.levels) {
    levels.push_back({{"name", l.name},
                      {"phase", num(l.phase)},
                      {"tempo_bpm", num(l.tempo_bpm)},
                      {"music_salience", num(l.music_salience)},
                      {"onset_at_beats", num(l.onset_at_beats)},
                      {"allowed", l.allowed},
                      {"evidence_p", l.allowed ? num(l.evidence.p_value) : ordered_json(nullptr)},
                      {"observed_share", l.allowed ? num(l.evidence.observed_share) : ordered_json(nullptr)},
                      {"chance_share", l.allowed ? num(l.evidence.chance_share) : ordered_json(nullptr)},
                      {"lock", l.allowed ? num(l.lock.lock) : ordered_json(nullptr)},
                      {"lock_p", l.allowed ? num(l.lock.p_value) : ordered_json(nullptr)},
                      {"lock_beats_per_cycle", l.lock.beats_per_cycle}});
  }
  return {{"mode", sync::to_string(c.mode)},
          {"level", c.level},
          {"basis", c.basis},
          {"tempo_bpm", num(c.tempo_bpm)},
          {"tempo_music_bpm", num(c.tempo_music_bpm)},
          {"reason", c.reason},
          {"levels", levels}};
}

ordered_json basis_json(const reduce::BasisResult* b) {
  if (b == nullptr) return nullptr;
  ordered_json contribution = ordered_json::array();
  for (double c : b->contribution) contribution.push_back(num(c));
  return ordered_json{
      {"frames", b->frames.size()},
      {"frames_used", b->frames},
      {"dim", b->dim},
      {"rank", b->rank},
      {"contribution", contribution},
      {"error_total_m", num(b->errors.error_total_m)},
      {"mean_marker_error_m", num(b->errors.mean_marker_error_m)},
      {"mean_marker_error_at_keyposes_m", num(b->errors.mean_marker_error_at_keyposes_m)},
      {"error_frames", b->errors.frames},
      {"eigenvalues_m2", numbers(b->eigenvalues)},
  };
}

ordered_json optional_num(const std::optional<double>& v) { return v ? num(*v) : ordered_json(nullptr); }

ordered_json alignment_object(const pipeline::AnalyzeResult& r) {
  const score::Alignment& a = r.alignment;
  const score::CandidateShare& k = r.keypose_candidates;
  const sync::Measure& m = r.sync.measure;
  return {
      {"bas_fact", optional_num(a.fact.score)},
      {"bas_bailando", optional_num(a.bailando.score)},
      {"score_rate_hz", num(a.rate_hz)},
      {"score_rate", a.resampled ? "resampled" : "native"},
      {"motion_rate_hz", num(a.motion_rate_hz)},
      {"resampling", a.resampled ? "natural cubic spline per coordinate, frames at i / score_rate_hz"
                                 : "none"},
      {"frames", a.frames},
      {"joint_set", a.joint_set},
      {"points", a.points},
      {"filled_samples", a.filled_samples},
      {"beats_s", numbers(a.beats_s)},
      {"music_beats_fact", a.fact.music_beats.size()},
      {"music_beats_bailando", a.bailando.music_beats.size()},
      {"motion_beats_fact", a.fact.motion_beats.size()},
      {"motion_beats_bailando", a.bailando.motion_beats.size()},
      {"beat_lock", num(m.beat.lock)},
      {"beat_lock_p", num(m.beat.p_value)},
      {"bar_lock", num(m.bar.lock)},
      {"bar_lock_p", num(m.bar.p_value)},
      {"bar_beats", m.bar.beats_per_cycle},
      {"keypose_evidence_observed_share", num(r.evidence.observed_share)},
      {"keypose_evidence_chance_share", num(r.evidence.chance_share)},
      {"keypose_evidence_p", num(r.evidence.p_value)},
      {"keypose_evidence_locked", r.evidence.locked},
      {"keyposes_with_candidates", k.keyposes},
      {"keypose_candidate_within_1_frame", k.within_1_frame},
      {"keypose_candidate_within_1_frame_share", num(k.share)},
      {"keypose_candidate_mean_abs_offset_frames", num(k.mean_abs_offset_frames)},
      {"warnings", a.warnings},
  };
}

const char* status_name(motion::FrameStatus s) {
  switch (s) {
    case motion::FrameStatus::valid: return "valid";
    case motion::FrameStatus::frozen: return "frozen";
    case motion::FrameStatus::missing: return "missing";
  }
  return "?";
}

}  // namespace

std::string result_json(const pipeline::AnalyzeResult& r) {
  const motion::Clip& clip = r.clip;
  const auto& o = r.options;

  std::size_t frozen = 0, missing = 0;
  for (auto s : clip.status()) {
    frozen += s == motion::FrameStatus::frozen ? 1 : 0;
    missing += s == motion::FrameStatus::missing ? 1 : 0;
  }
  // Invalid frames as runs [first, last] with their reason: compact and readable.
  ordered_json invalid = ordered_json::array();
  for (std::size_t f = 0; f < clip.frames();) {
    if (clip.valid(f)) {
      ++f;
      continue;
    }
    std::size_t e = f;
    while (e + 1 < clip.frames() && clip.status()[e + 1] == clip.status()[f]) ++e;
    invalid.push_back({{"first_frame", f}, {"last_frame", e}, {"reason", status_name(clip.status()[f])}});
    f = e + 1;
  }

  ordered_json candidates = ordered_json::array();
  for (const auto& c : r.pauses.candidates) {
    candidates.push_back({{"frame", c.frame},
                          {"time_s", num(c.time_s)},
                          {"source", pause::to_string(c.source)},
                          {"energy_global_m_s", num(c.energy_global_m_s)},
                          {"energy_local_m_s", num(c.energy_local_m_s)}});
  }
  ordered_json keyposes = ordered_json::array();
  for (std::size_t i = 0; i < r.keyposes.keyposes.size(); ++i) {
    const auto& k = r.keyposes.keyposes[i];
    ordered_json frames = ordered_json::array();
    for (std::size_t c : k.candidates) frames.push_back(r.pauses.candidates[c].frame);
    const keypose::Strength st = i < r.strengths.size() ? r.strengths[i] : keypose::Strength{};
    keyposes.push_back({{"frame", k.frame},
                        {"time_s", num(k.time_s)},
                        {"beat_s", num(k.beat_s)},
                        {"candidate_frames", frames},
                        {"depth", num(st.depth)},
                        {"offset_ms", num(st.offset_s * 1000.0)},
                        {"closeness", num(st.closeness)},
                        {"strength", num(st.strength)}});
  }

  ordered_json weights = o.pause.weights.empty() ? ordered_json("uniform") : ordered_json(o.pause.weights);
  ordered_json doc = {
      {"keypose_version", ::keypose::version()},
      {"input",
       {{"motion",
         {{"source", clip.source()},
          {"format", clip.format()},
          {"frames", clip.frames()},
          {"valid_frames", clip.valid_frames()},
          {"frozen_frames", frozen},
          {"missing_frames", missing},
          {"invalid_runs", invalid},
          {"markers", clip.markers()},
          {"names", clip.names()},
          {"centre_markers", clip.centre_markers()},
          {"rate_hz", r.read_rate_hz > 0.0 ? r.read_rate_hz : clip.rate_hz()},
          {"time_base",
           {{"rule", clip.time_base().rule},
            {"nominal_rate_hz", num(clip.time_base().nominal_rate_hz)},
            {"span_start_s", num(clip.time_base().span_start_s)},
            {"span_end_s", num(clip.time_base().span_end_s)}}},
          {"duration_s", num(clip.duration_s())},
          {"last_frame_s", num(clip.last_frame_s())},
          {"file_units", motion::to_string(clip.source_unit())},
          {"file_up_axis", motion::to_string(clip.source_up_axis())},
          {"up_axis", motion::to_string(clip.up_axis())},
          {"up_axis_detected", clip.up_axis_detected()},
          {"heading_pair", clip.heading_pair() ? ordered_json(*clip.heading_pair()) : ordered_json(nullptr)},
          {"dropped_points", clip.dropped_points()},
          {"filled_samples", clip.filled_samples()}}},
        {"audio",
         {{"path", r.audio.path},
          {"format", r.audio.format},
          {"rate_hz", num(r.audio.rate_hz)},
          {"channels", r.audio.channels},
          {"duration_s", num(r.audio.duration_s)},
          {"offset_s", num(r.audio.offset_s)}}}}},
      {"frames", clip.frames()},
      {"rate_hz", clip.rate_hz()},
      {"tempo_bpm", num(r.beats.tempo_bpm)},
      {"tempo_music_bpm", num(r.level.tempo_music_bpm)},
      {"tempo_choice", tempo_choice_json(r.level)},
      {"beat_period_s", num(r.beats.period_s)},
      {"beat_confidence", num(r.beats.confidence)},
      {"beats_s", numbers(r.beats_motion_s)},
      {"candidates", candidates},
      {"keyposes", keyposes},
      {"sync", sync_json(r)},
      {"keypose_evidence", evidence_json(r.evidence)},
      {"alignment", alignment_object(r)},
      {"pose_space", reduce::to_string(r.reduction.space)},
      {"dim", r.reduction.dim},
      {"vocabulary", ordered_json::parse(vocab::to_json(r.vocabulary, r.vocabulary_input))},
      {"pca",
       {{"keypose", basis_json(r.reduction.keypose.get())},
        {"uniform", basis_json(r.reduction.uniform.get())},
        {"all_frames", basis_json(r.reduction.all_frames.get())}}},
      {"energy",
       {{"form", pause::to_string(o.pause.form)},
        {"threshold_mode", pause::to_string(o.pause.threshold_mode)},
        {"threshold_global_m_s", num(r.pauses.threshold_global_m_s)},
        {"threshold_local_m_s", num(r.pauses.threshold_local_m_s)},
        {"velocity_half_window_frames", r.pauses.velocity_half_window_frames},
        {"minimum_half_window_frames", r.pauses.minimum_half_window_frames},
        {"minima_global", r.pauses.minima_global},
        {"minima_local", r.pauses.minima_local}}},
      {"keypose_selection",
       {{"window_s", num(r.keyposes.window_s)},
        {"beats_in_motion", r.keyposes.beats_in_motion},
        {"beats_with_keypose", r.keyposes.keyposes.size()},
        {"beats_without_candidate", r.keyposes.beats_without_candidate},
        {"beats_on_invalid_frames", r.keyposes.beats_on_invalid_frames},
        {"beats_sharing_a_frame", r.keyposes.beats_sharing_a_frame}}},
      {"options",
       {{"rate_hz", num(o.read.rate_hz)},  // 0 = the file's
        {"asf_path", o.read.asf_path},
        {"take", o.read.take},
        {"frozen_min_frames", o.prepare.frozen_min_frames},
        {"up_axis", o.prepare.up_axis ? ordered_json(motion::to_string(*o.prepare.up_axis)) : ordered_json(nullptr)},
        {"detect_up_axis", o.prepare.detect_up_axis},
        {"gap_fill", motion::to_string(o.prepare.gap_fill)},
        {"max_gap_s", num(o.prepare.max_gap_s)},
        {"lowpass_hz", num(o.prepare.lowpass_hz)},
        {"drop_unseen", o.prepare.drop_unseen},
        {"centre_names", o.prepare.centre_names},
        {"heading_names", o.prepare.heading_names},
        {"velocity_window_s", num(o.pause.velocity_window_s)},
        {"energy_form", pause::to_string(o.pause.form)},
        {"weights", weights},
        {"threshold_mode", pause::to_string(o.pause.threshold_mode)},
        {"threshold_quantile", num(o.pause.threshold_quantile)},
        {"threshold_m_s", num(o.pause.threshold_m_s)},
        {"minimum_half_window_s", num(o.pause.minimum_half_window_s)},
        {"min_bpm", num(o.beat.min_bpm)},
        {"max_bpm", num(o.beat.max_bpm)},
        {"analysis_rate_hz", num(o.beat.onset.analysis_rate_hz)},  // 0 = the file's rate
        {"onset_window_s", num(o.beat.onset.window_s)},
        {"onset_hop_s", num(o.beat.onset.hop_s)},
        {"onset_spectrum", beat::to_string(o.beat.onset.spectrum)},
        {"tempo_mode", beat::to_string(o.beat.mode)},
        {"tempo_hint_bpm", num(o.beat.tempo_hint_bpm)},
        {"window_s", num(o.keypose.window_s)},
        {"window_centre", o.window_on_dancer ? "dancer" : "beat"},
        {"window_centre_s", num(o.keypose.centre_s)},
        {"dance_clock", io::to_string(o.read.dance_clock)},
        {"sync", sync::to_string(o.sync.mode)},
        {"sync_search_s", num(o.sync.search_s)},
        {"sync_max_drift", num(o.sync.max_drift)},
        {"beat_level", sync::to_string(o.beat_level)},
        {"pose", reduce::to_string(o.reduce.space)},
        {"dim", o.reduce.dim},
        {"classes", o.vocabulary.classes},
        {"audio_offset_s", o.audio_offset_s ? num(*o.audio_offset_s) : ordered_json(nullptr)}}},
      {"warnings", r.warnings},
  };
  return doc.dump(2) + "\n";
}

std::string score_json(const pipeline::AnalyzeResult& r) {
  ordered_json doc = {{"motion", r.clip.source()},
                      {"song", r.audio.path},
                      {"audio_offset_s", num(r.audio.offset_s)},
                      {"sync_applied", r.sync.applied},
                      {"tempo_bpm", num(r.beats.tempo_bpm)}};
  const ordered_json alignment = alignment_object(r);
  for (auto it = alignment.begin(); it != alignment.end(); ++it) doc[it.key()] = *it;
  doc["analysis_warnings"] = r.warnings;
  return doc.dump(2) + "\n";
}

std::string energy_csv(const pipeline::AnalyzeResult& r) {
  std::string out =
      "time_s,energy_global_m_s,energy_local_m_s,threshold_global_m_s,threshold_local_m_s,valid\n";
  const std::string tg = number(r.pauses.threshold_global_m_s);
  const std::string tl = number(r.pauses.threshold_local_m_s);
  for (std::size_t f = 0; f < r.clip.frames(); ++f) {
    out += number(r.clip.time_s(f));
    out += ',';
    out += number(r.pauses.energy_global_m_s[f]);
    out += ',';
    out += number(r.pauses.energy_local_m_s[f]);
    out += ',' + tg + ',' + tl + ',';
    out += r.clip.valid(f) ? "1\n" : "0\n";
  }
  return out;
}

std::string keyposes_csv(const pipeline::AnalyzeResult& r) {
  std::string out = "frame,time_s,beat_s,source,candidate_frames\n";
  for (const auto& k : r.keyposes.keyposes) {
    unsigned fired = 0;
    std::string frames;
    for (std::size_t i : k.candidates) {
      const auto& c = r.pauses.candidates[i];
      fired |= static_cast<unsigned>(c.source);
      if (!frames.empty()) frames += ' ';
      frames += std::to_string(c.frame);
    }
    out += std::to_string(k.frame) + ',' + number(k.time_s) + ',' + number(k.beat_s) + ',' +
           pause::to_string(static_cast<pause::Source>(fired)) + ',' + frames + '\n';
  }
  return out;
}

std::string latent_csv(const pipeline::AnalyzeResult& r, const reduce::BasisResult* b) {
  if (b == nullptr) return "";
  std::string out = "time_s";
  for (std::size_t i = 1; i <= b->dim; ++i) out += ",z" + std::to_string(i);
  out += ",valid\n";
  for (std::size_t f = 0; f < r.clip.frames(); ++f) {
    out += number(r.clip.time_s(f));
    for (std::size_t i = 0; i < b->dim; ++i) out += ',' + number(b->latent[f * b->dim + i]);
    out += r.clip.valid(f) ? ",1\n" : ",0\n";
  }
  return out;
}

std::string beats_txt(const std::vector<double>& beats_s) {
  std::string out;
  for (double b : beats_s) out += number(b) + '\n';
  return out;
}

void write_file(const std::string& path, std::string_view content) {
  detail::write_file_atomically(path, content);
}

std::vector<std::string> write_files(const std::string& out_dir_string,
                                     const std::vector<ExtraFile>& files) {
  if (out_dir_string.empty()) throw OptionError("--out: an output folder is needed");
  const fs::path out_dir = fs::absolute(fs::path(out_dir_string)).lexically_normal();
  std::error_code ec;
  const bool exists = fs::exists(out_dir, ec);
  if (exists && !fs::is_directory(out_dir, ec)) {
    throw InputError(out_dir.string() + ": exists and is not a folder");
  }
  fs::path parent = out_dir.parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw InputError(parent.string() + ": cannot create folder: " + ec.message());

  const fs::path staging = detail::staging_sibling(out_dir);
  fs::remove_all(staging, ec);
  fs::create_directory(staging, ec);
  if (ec) throw InputError(staging.string() + ": cannot create a staging folder: " + ec.message());
  std::vector<std::string> written;
  try {
    for (const auto& [name, content] : files) {
      const fs::path target = staging / name;
      if (target.parent_path() != staging) {
        fs::create_directories(target.parent_path(), ec);
        if (ec) throw InputError(target.parent_path().string() + ": cannot create folder: " + ec.message());
      }
      detail::write_file_atomically(target, content);
    }
    if (!exists) {
      fs::rename(staging, out_dir, ec);
      if (ec) throw InputError(out_dir.string() + ": cannot move results into place: " + ec.message());
    } else {
      for (const auto& [name, content] : files) {
        const fs::path target = out_dir / name;
        if (target.parent_path() != out_dir) {
          fs::create_directories(target.parent_path(), ec);
          if (ec) throw InputError(target.parent_path().string() + ": cannot create folder: " + ec.message());
        }
        fs::rename(staging / name, target, ec);
        if (ec) throw InputError((out_dir / name).string() + ": cannot move into place: " + ec.message());
      }
      fs::remove_all(staging, ec);
    }
  } catch (...) {
    std::error_code ignore;
    fs::remove_all(staging, ignore);
    throw;
  }
  for (const auto& f : files) written.push_back((out_dir / f.first).string());
  return written;
}

std::vector<std::string> write_analysis(const pipeline::AnalyzeResult& r, const std::string& out_dir,
                                        const std::vector<ExtraFile>& extra, const OutputOptions& options) {
  std::vector<ExtraFile> files = {
      {"result.json", result_json(r)},
      {"energy.csv", energy_csv(r)},
      {"keyposes.csv", keyposes_csv(r)},
      {"beats.txt", beats_txt(r.beats_motion_s)},
  };
  if (r.reduction.keypose) files.emplace_back("latent_keypose.csv", latent_csv(r, r.reduction.keypose.get()));
  if (r.reduction.uniform) files.emplace_back("latent_uniform.csv", latent_csv(r, r.reduction.uniform.get()));
  if (r.reduction.all_frames) {
    files.emplace_back("latent_all_frames.csv", latent_csv(r, r.reduction.all_frames.get()));
  }
  if (options.html) {
    files.emplace_back("report.html", report_html(r, options.html_options));
    if (options.html_options.audio == ReportAudio::link && !r.audio.path.empty()) {
      files.emplace_back(linked_song_name(r), detail::read_file(r.audio.path, detail::kSongFileLimit));
    }
  }
  if (options.svg_figures) {
    for (auto& f : figures_svg(r)) files.emplace_back("figures/" + f.first, std::move(f.second));
  }
  files.insert(files.end(), extra.begin(), extra.end());
  std::vector<std::string> written = write_files(out_dir, files);
  // A latent file, report or figure of an earlier run that this run does not write would
  // contradict result.json: remove it (it is our own output, named by us).
  std::vector<std::string> ours = {"latent_keypose.csv", "latent_uniform.csv", "latent_all_frames.csv",
                                   "report.html"};
  // (A song copy of an earlier `--report-audio link` run is left alone: the user may have put a
  // file of that name there.)
  for (const char* fig : {"timeline.svg", "keyposes.svg", "latent_keyposes.svg", "latent_keypose_basis.svg",
                          "latent_uniform_basis.svg"}) {
    ours.push_back(std::string("figures/") + fig);
  }
  for (const std::string& name : ours) {
    const bool now = std::any_of(files.begin(), files.end(), [&](const ExtraFile& f) { return f.first == name; });
    if (!now) {
      std::error_code ec;
      fs::remove(fs::path(out_dir) / name, ec);
    }
  }
  return written;
}

}  // namespace keypose::report
