// What each part of the beat tracker buys, on an annotated folder (default: the shared set):
// mean F and AMLt of the paper's literal method and of each step towards the default tracker.
//
//   build-bench/bench/beat_ablation [FOLDER]      (FOLDER holds NAME.wav + NAME.beats)
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "keypose/beat/evaluate.hpp"
#include "keypose/beat/tracker.hpp"

namespace fs = std::filesystem;
using namespace keypose::beat;

int main(int argc, char** argv) {
  const fs::path folder = argc > 1 ? fs::path(argv[1]) : fs::path(KEYPOSE_SOURCE_DIR) / ".." / "shared" / "data" / "beats";
  std::vector<fs::path> songs;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".wav") songs.push_back(e.path());
  }
  if (songs.empty()) {
    std::fprintf(stderr, "beat_ablation: no .wav in %s\n", folder.string().c_str());
    return 1;
  }
  struct Variant {
    const char* name;
    TrackOptions options;
  };
  std::vector<Variant> variants;
  TrackOptions paper;
  paper.mode = TempoMode::constant;
  paper.onset.spectrum = Spectrum::power;
  paper.min_bpm = 60.0;
  paper.max_bpm = 180.0;
  variants.push_back({"paper: power spectrum, constant tempo (60-180 BPM)", paper});
  TrackOptions log_constant = paper;
  log_constant.onset.spectrum = Spectrum::log_bands;
  variants.push_back({"+ log bands, constant tempo", log_constant});
  TrackOptions power_dynamic;
  power_dynamic.onset.spectrum = Spectrum::power;
  variants.push_back({"power spectrum, dynamic (prior + HMM)", power_dynamic});
  TrackOptions narrow;
  narrow.min_bpm = 60.0;
  narrow.max_bpm = 180.0;
  variants.push_back({"log bands, dynamic, range 60-180 BPM", narrow});
  variants.push_back({"default: log bands, dynamic, range 40-250 BPM", TrackOptions{}});

  std::printf("%-50s %7s %7s %7s\n", "variant", "F", "CMLt", "AMLt");
  for (const Variant& v : variants) {
    double f = 0.0, cmlt = 0.0, amlt = 0.0;
    for (const fs::path& song : songs) {
      fs::path annotation = song;
      annotation.replace_extension(".beats");
      const Scores s = evaluate_beats(read_beat_annotations(annotation.string()),
                                      track_file(song.string(), v.options).beats_s);
      f += s.f_measure;
      cmlt += s.cmlt;
      amlt += s.amlt;
    }
    const auto n = static_cast<double>(songs.size());
    std::printf("%-50s %7.3f %7.3f %7.3f\n", v.name, f / n, cmlt / n, amlt / n);
  }
  return 0;
}
