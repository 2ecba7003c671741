// Google Benchmark: each stage of `keypose analyze` at realistic sizes.
//
//   build-bench/bench/stage_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only
//
// Motion stages on a 10-minute, 120 Hz, 60-marker synthetic capture (bench/synthetic_capture.hpp;
// bench/motion_stage runs the whole stage on an hour and reads its peak memory), in marker-samples
// per second; reading and the report on a 4-minute example dance (the built-in demo at 25 Hz with
// its 44.1 kHz song). The song's stages are in bench/beat_bench. Machines here are noisy: compare
// medians, and ratios measured in the same run.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "keypose/demo/synth.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/keypose/select.hpp"
#include "keypose/pause/energy.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/reduce/pca.hpp"
#include "keypose/report/html.hpp"
#include "keypose/report/write.hpp"
#include "synthetic_capture.hpp"

namespace {

namespace fs = std::filesystem;
using keypose::motion::Clip;

constexpr double kCaptureS = 600.0;

const Clip& capture() {
  static const Clip clip = keypose::motion::prepare(keypose::bench::synthetic_capture(kCaptureS, 120.0, 60));
  return clip;
}

std::vector<double> beat_grid(const Clip& clip) {
  std::vector<double> beats;
  for (double b = 0.0; b <= clip.last_frame_s(); b += 0.5) beats.push_back(b);
  return beats;
}

const keypose::pause::Result& pauses() {
  static const keypose::pause::Result r = keypose::pause::find_pauses(capture());
  return r;
}

const std::vector<std::size_t>& keypose_frames() {
  static const std::vector<std::size_t> frames = [] {
    std::vector<std::size_t> out;
    for (const auto& k : keypose::keypose::select_keyposes(capture(), beat_grid(capture()), pauses().candidates).keyposes) {
      out.push_back(k.frame);
    }
    return out;
  }();
  return frames;
}

void set_marker_rate(benchmark::State& state, const Clip& clip) {
  state.counters["marker_samples_per_s"] = benchmark::Counter(
      static_cast<double>(clip.frames() * clip.markers()), benchmark::Counter::kIsIterationInvariantRate);
}

// A 4-minute example dance, written once per run into a temporary folder.
const std::string& dance_path() {
  static const std::string path = [] {
    const fs::path dir = fs::temp_directory_path() / "keypose-stage-bench";
    keypose::demo::DemoOptions o;
    o.duration_s = 240.0;
    keypose::demo::write_demo_dance(dir.string(), o);
    return dir.string();
  }();
  return path;
}

const keypose::pipeline::AnalyzeResult& analysis() {
  static const keypose::pipeline::AnalyzeResult r = [] {
    keypose::pipeline::AnalyzeOptions o;
    o.reduce.keep_reconstructions = true;  // as the CLI does for its report
    return keypose::pipeline::analyze(dance_path(), o);
  }();
  return r;
}

void BM_Prepare(benchmark::State& state) {
  const keypose::motion::RawMotion raw = keypose::bench::synthetic_capture(kCaptureS, 120.0, 60);
  for (auto _ : state) {
    state.PauseTiming();
    keypose::motion::RawMotion copy = raw;
    state.ResumeTiming();
    benchmark::DoNotOptimize(keypose::motion::prepare(std::move(copy)));
  }
  set_marker_rate(state, capture());
  state.SetLabel("gap fill, frozen runs, up axis (10 min, 120 Hz, 60 markers)");
}
BENCHMARK(BM_Prepare)->Unit(benchmark::kMillisecond);

void BM_Pauses(benchmark::State& state) {
  capture();  // made before the clock runs
  for (auto _ : state) benchmark::DoNotOptimize(keypose::pause::find_pauses(capture()));
  set_marker_rate(state, capture());
  state.SetLabel("velocities, E_G, E_L, candidates");
}
BENCHMARK(BM_Pauses)->Unit(benchmark::kMillisecond);

void BM_Keyposes(benchmark::State& state) {
  pauses();
  const std::vector<double> beats = beat_grid(capture());
  for (auto _ : state) {
    benchmark::DoNotOptimize(keypose::keypose::select_keyposes(capture(), beats, pauses().candidates));
  }
  set_marker_rate(state, capture());
}
BENCHMARK(BM_Keyposes)->Unit(benchmark::kMillisecond);

void BM_Reduce(benchmark::State& state) {
  keypose::reduce::Options o;
  o.space = state.range(0) == 0 ? keypose::reduce::PoseSpace::heading : keypose::reduce::PoseSpace::world;
  keypose_frames();
  for (auto _ : state) benchmark::DoNotOptimize(keypose::reduce::reduce(capture(), keypose_frames(), o));
  set_marker_rate(state, capture());
  state.SetLabel(std::string(keypose::reduce::to_string(o.space)) +
                 ": three bases fitted, every frame projected and reconstructed");
}
BENCHMARK(BM_Reduce)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_ReadDanceFolder(benchmark::State& state) {
  const std::string& path = dance_path();  // written before the clock runs
  for (auto _ : state) benchmark::DoNotOptimize(keypose::pipeline::load_motion(path));
  state.SetLabel("4-minute dance folder: JSON parse + prepare");
}
BENCHMARK(BM_ReadDanceFolder)->Unit(benchmark::kMillisecond);

void BM_AnalyzeDance(benchmark::State& state) {
  keypose::pipeline::AnalyzeOptions o;
  o.reduce.keep_reconstructions = true;
  const std::string& path = dance_path();
  for (auto _ : state) benchmark::DoNotOptimize(keypose::pipeline::analyze(path, o));
  state.SetLabel("4-minute dance, read while its song is tracked: everything but the report");
}
BENCHMARK(BM_AnalyzeDance)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReportHtml(benchmark::State& state) {
  const auto& r = analysis();
  keypose::report::HtmlOptions o;
  o.audio = state.range(0) == 0 ? keypose::report::ReportAudio::embed : keypose::report::ReportAudio::none;
  for (auto _ : state) benchmark::DoNotOptimize(keypose::report::report_html(r, o));
  state.SetLabel(state.range(0) == 0 ? "report.html of a 4-minute dance, its WAV song encoded to MP3 and embedded"
                                     : "report.html of a 4-minute dance, no song");
}
BENCHMARK(BM_ReportHtml)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
