// Google Benchmark: the onset function and the tracker on a 4-minute song (the built-in
// example's music, rendered at 44.1 kHz), in seconds of audio per second.
//
//   build-bench/bench/beat_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
//
// Machines here are noisy: compare medians, and ratios measured in the same run.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "keypose/audio/decode.hpp"
#include "keypose/beat/tracker.hpp"
#include "keypose/demo/synth.hpp"

namespace {

namespace fs = std::filesystem;

constexpr double kSongS = 240.0;

// The song, written once per run into a temporary folder.
const std::string& song_path() {
  static const std::string path = [] {
    const fs::path dir = fs::temp_directory_path() / "keypose-beat-bench";
    keypose::demo::DemoOptions o;
    o.duration_s = kSongS;
    keypose::demo::write_demo_dance(dir.string(), o);
    return (dir / "audio.wav").string();
  }();
  return path;
}

const keypose::audio::Signal& song() {
  static const keypose::audio::Signal signal = keypose::audio::read_mono(song_path());
  return signal;
}

void set_audio_rate(benchmark::State& state, double seconds) {
  state.counters["audio_s_per_s"] =
      benchmark::Counter(seconds, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_OnsetFunction(benchmark::State& state) {
  const auto& s = song();
  keypose::beat::OnsetOptions o;
  if (state.range(0) == 1) o.spectrum = keypose::beat::Spectrum::power;
  for (auto _ : state) benchmark::DoNotOptimize(keypose::beat::onset_function(s.samples, s.rate_hz, o));
  set_audio_rate(state, s.duration_s());
  state.SetLabel(state.range(0) == 1 ? "power (paper literal)" : "log bands (default)");
}
BENCHMARK(BM_OnsetFunction)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_TrackOnsets(benchmark::State& state) {
  const auto& s = song();
  keypose::beat::OnsetOptions oo;
  const std::vector<float> d = keypose::beat::onset_function(s.samples, s.rate_hz, oo);
  keypose::beat::TrackOptions t;
  t.mode = state.range(0) == 1 ? keypose::beat::TempoMode::constant : keypose::beat::TempoMode::dynamic;
  const double rate = oo.value_rate_hz(oo.rate_for(s.rate_hz));
  for (auto _ : state) benchmark::DoNotOptimize(keypose::beat::track_onsets(d, rate, t));
  set_audio_rate(state, s.duration_s());
  state.SetLabel(state.range(0) == 1 ? "constant tempo" : "dynamic (HMM)");
}
BENCHMARK(BM_TrackOnsets)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_TrackFile(benchmark::State& state) {
  const std::string& path = song_path();
  for (auto _ : state) benchmark::DoNotOptimize(keypose::beat::track_file(path));
  set_audio_rate(state, kSongS);
  state.SetLabel("decode (WAV) + onset + track, two threads");
}
BENCHMARK(BM_TrackFile)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
