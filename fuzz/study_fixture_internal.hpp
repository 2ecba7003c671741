// The study both study targets start from: two dances (d1 with a song, d2 without), three trials
// per participant, written into the scratch folder as `keypose study create` would write them.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "fuzz_support.hpp"
#include "keypose/study/study.hpp"

namespace keypose::fuzz {

inline constexpr const char* kStudyId = "00112233445566778899aabbccddeeff";

/// A player file (docs/report.md, PlayerData) with the original and both conditions.
inline std::string player_json(bool with_audio) {
  nlohmann::json tracks = nlohmann::json::array();
  for (const char* id : {"keypose", "original", "uniform"}) {
    tracks.push_back({{"id", id},
                      {"label", id},
                      {"origin", "b64:f32:AAAAAAAAAAAAAAAA"},
                      {"offsets_mm", "b64:i16:AAAA"}});
  }
  nlohmann::json player = {{"rate_hz", 30.0},
                           {"step", 4},
                           {"source_rate_hz", 120.0},
                           {"frames", 2},
                           {"points", 1},
                           {"bones", nlohmann::json::array()},
                           {"tracks", tracks},
                           {"order", {"keypose", "original", "uniform"}},
                           {"keyposes_s", {0.5}}};
  player["audio"] =
      with_audio
          ? nlohmann::json{{"src", "dances/d1.mp3"}, {"offset_s", 0.25}, {"duration_s", 10.0}}
          : nlohmann::json(nullptr);
  return player.dump();
}

/// The fixture study, its files written under `folder` of the scratch folder; returns it as
/// read_study reads it back.
inline study::Study write_fixture_study(const std::string& folder) {
  study::Study s;
  s.id = kStudyId;
  s.created_utc = "2026-12-13T00:00:00Z";
  s.trials_per_participant = 3;
  s.randomisation.seed = 12345;
  for (const char* id : {"d1", "d2"}) {
    study::Dance d;
    d.id = id;
    d.name = std::string("DANCE_") + id;
    d.analysis = (scratch_dir() / folder / id).string();
    d.player = std::string("dances/") + id + ".player.json";
    const bool with_song = d.id == "d1";
    if (with_song) {
      d.song = "dances/d1.mp3";
      write_scratch(folder + "/dances/d1.mp3", "ID3\x03 not really an mp3");
    }
    write_scratch(folder + "/" + d.player, player_json(with_song));
    s.dances.push_back(d);
  }
  return study::read_study(write_scratch(folder + "/STUDY.json", study::study_json(s)));
}

}  // namespace keypose::fuzz
