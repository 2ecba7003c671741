// The perceptual study (docs/study.md): STUDY.json, `keypose study create`, and the trials each
// participant gets.
//
//   analysis folders (report.html) ─► create_study ─► STUDY.json + dances/<id>.player.json + songs
//   STUDY.json ─► read_study ─► Study ─► assign(study, p) ─► participant p's trials
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace keypose::study {

/// The schema STUDY.json carries.
inline constexpr const char* kStudySchema = "keypose-study/1";
/// The question of the paper (Perera et al., Table 2).
inline constexpr const char* kDefaultQuestion = "Which of A and B moves more naturally?";
/// The instructions shown before the first trial when none are given.
extern const char* const kDefaultInstructions;
/// Most trials one participant gets.
inline constexpr std::size_t kMaxTrialsPerParticipant = 10'000;
/// The track every dance's player data holds besides the two conditions.
inline constexpr const char* kOriginalTrack = "original";

/// How trials are randomised (STUDY.json `randomisation`).
struct Randomisation {
  /// Seeds each participant's trial order with the participant number (assign). Any 64-bit
  /// value; a random one drawn by create_study is below 2^53 so that it reads back exactly in
  /// JavaScript too.
  std::uint64_t seed = 0;
  std::string sides = "counterbalanced";  ///< the only value: A = conditions[(p + dance) mod 2]
  std::string order = "shuffled";         ///< the only value: shuffled per participant
};

/// One dance of the study (STUDY.json `dances[i]`).
struct Dance {
  std::string id;        ///< "d1", "d2", … in the order the analysis folders were given
  std::string name;      ///< the analysis folder's name (two dances may share it)
  std::string analysis;  ///< the analysis folder, absolute
  std::string player;    ///< PlayerData (docs/report.md), relative to STUDY.json's folder
  std::optional<std::string> song;  ///< the song the player plays, relative to STUDY.json's folder
};

/// STUDY.json (docs/study.md).
struct Study {
  std::string schema = kStudySchema;
  std::string id;           ///< 32 lower-case hex digits: random, names the study in the database
  std::string created_utc;  ///< "YYYY-MM-DDTHH:MM:SSZ"
  std::string question = kDefaultQuestion;
  std::string instructions = kDefaultInstructions;
  std::size_t trials_per_participant = 0;  ///< [1, kMaxTrialsPerParticipant]
  Randomisation randomisation;
  std::array<std::string, 2> conditions{"keypose", "uniform"};  ///< track ids compared
  std::vector<Dance> dances;                                    ///< at least one
  /// Not in the file: the STUDY.json this study was read from or written to (absolute), against
  /// whose folder `Dance::player` and `Dance::song` resolve. Empty for a study built in memory.
  std::string path;
};

/// Reads and validates STUDY.json: the schema, every field's type and range, unique dance ids,
/// relative paths inside the study's folder, and that every player and song file exists. Throws
/// InputError naming the file and the JSON path of the bad field (e.g. `dances[1].player`), what
/// was expected and what was found; a missing player or song file is named.
Study read_study(const std::string& path);

/// The text of STUDY.json (two-space indented, ends with a newline). `path` is not written.
std::string study_json(const Study& study);

/// The absolute path of a file named relative to the study's folder (Dance::player, Dance::song).
std::string study_file(const Study& study, const std::string& relative);

/// Options of `keypose study create`.
struct CreateOptions {
  /// STUDY.json to write; the folder `dances/` is written beside it. Required.
  std::string out;
  std::string question = kDefaultQuestion;          ///< non-empty, ≤ 1000 characters
  std::string instructions = kDefaultInstructions;  ///< ≤ 20000 characters (may be empty)
  /// Trials per participant. 0 (default) = every dance once. Fewer than the dances: the first
  /// `trials` of the participant's shuffled order. More: after every dance once, every dance
  /// again with its sides swapped (in a new shuffled order), and so on (assign). Range
  /// [0, kMaxTrialsPerParticipant].
  std::size_t trials = 0;
  /// The randomisation seed; unset = random (below 2^53), recorded in STUDY.json either way.
  std::optional<std::uint64_t> seed;
  /// The two tracks compared: ids of tracks of every dance's player (the report's "keypose" and
  /// "uniform", or an extra track). Distinct, not "original".
  std::array<std::string, 2> conditions{"keypose", "uniform"};
  /// Extra tracks (`--track ID=FILE`): id → a motion file of any supported format (io::read_motion,
  /// prepared with default options) with the analysis's frames and points, in the analysis's
  /// point order, world coordinates. `{name}` in FILE is replaced by each analysis folder's name,
  /// so that one option gives every dance its own file. Ids: letters, digits, '_' and '-', not a
  /// track the report already has.
  std::vector<std::pair<std::string, std::string>> extra_tracks;
  /// Replace an existing STUDY.json (a new study id and seed: votes collected under the old one
  /// no longer match). Default false: an existing `out` is an OptionError.
  bool force = false;
  /// Throws OptionError naming the option and its allowed values.
  void validate() const;
};

/// `keypose study create`: reads each analysis folder's report.html data block (its `player`: the
/// original and the reconstructions) and writes, all or nothing, `options.out` (STUDY.json) and
/// beside it `dances/<id>.player.json` (PlayerData with the original and the two conditions only;
/// `audio.src` names the song file relative to STUDY.json's folder) and `dances/<id>.<ext>` (the
/// song: an embedded one decoded, a linked one copied). Files are staged in a hidden folder beside
/// STUDY.json and moved into place, STUDY.json last. Returns the study written (`path` set).
///
/// Throws OptionError for bad options (no folder, a folder given twice, an existing `out` without
/// `force`); InputError naming the file for a missing or corrupt report.html (the byte offset of
/// bad JSON), a player without a condition (naming the folder and the tracks it has), an extra
/// track whose frames or points differ from the analysis's, a missing song file.
Study create_study(const std::vector<std::string>& analysis_dirs, const CreateOptions& options);

/// One trial of a participant.
struct Trial {
  std::size_t index = 0;  ///< position in the participant's sequence, 0 … T−1
  std::size_t dance = 0;  ///< index into Study::dances
  std::string dance_id;
  std::string condition_a;  ///< shown as A
  std::string condition_b;  ///< shown as B
  std::size_t repeat = 0;   ///< 0 = the dance's first showing to this participant, 1 = second …
};

/// Participant p's trials (docs/study.md, "Trials and assignment"), a pure function of
/// (study, p): T = trials_per_participant trials in rounds of D = dances.size(); round r is the
/// dances 0 … D−1 in an order shuffled (Fisher–Yates) by a xoshiro256** generator seeded from
/// (seed, p), the rounds drawn one after another from the same generator, the sequence cut after
/// T trials; in round r, dance i has A = conditions[(p + i + r) mod 2], B the other.
/// Asserts that the study has at least one dance and T ≥ 1 (read_study and create_study ensure it).
std::vector<Trial> assign(const Study& study, std::size_t participant_number);

}  // namespace keypose::study
