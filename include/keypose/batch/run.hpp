// A batch: every item analysed into DIR/<name>/ by a pool of threads, each folder written all or
// nothing with its record (item.json), finished items skipped on a rerun, failures isolated;
// then DIR/summary.csv, DIR/summary.json and DIR/corpus.html (docs/batch.md).
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "keypose/batch/items.hpp"
#include "keypose/pipeline/settings.hpp"
#include "keypose/report/write.hpp"

namespace keypose::batch {

/// An undefined number of a record (a basis that does not exist, an item that failed).
inline constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();

/// The record of one item: a row of the summary, and DIR/<name>/item.json.
struct ItemRecord {
  std::string name;
  std::string status;  ///< "ok" or "failed"
  std::string error;   ///< failed: the error's message (it names the file and the place)
  std::string error_kind;  ///< failed: "input" (bad data), "option" (bad option), "internal"
  bool resumed = false;    ///< finished by an earlier run with the same inputs (not rerun)
  std::string motion;      ///< as given (absolute when discovered or from a manifest)
  std::string audio;       ///< the song used ("" when the item failed before it was known)
  std::size_t frames = 0;
  double duration_s = 0.0;  ///< frames / rate
  double tempo_bpm = 0.0;
  std::size_t beats = 0;     ///< beats inside the motion
  std::size_t keyposes = 0;
  std::size_t dim = 0;       ///< d of the errors
  /// ρ(1..5) of the keypose and the uniform basis; NaN when the basis does not exist (< 2 keyposes).
  std::array<double, 5> rho_keypose{kUndefined, kUndefined, kUndefined, kUndefined, kUndefined};
  std::array<double, 5> rho_uniform{kUndefined, kUndefined, kUndefined, kUndefined, kUndefined};
  double error_keypose_m = kUndefined;  ///< d′ = Σ_t ‖P^l(t) − P(t)‖ of the keypose basis (eq. 12), m; NaN if none
  double error_uniform_m = kUndefined;  ///< d″, the same for the uniform basis, m; NaN if none
  double error_ratio = kUndefined;      ///< (d″ − d′) / d′; NaN when undefined
  // The clock and the evidence (result.json → sync, keypose_evidence, tempo_music_bpm).
  double tempo_music_bpm = kUndefined;  ///< the music alone (tempo_bpm is the level chosen)
  double rate_hz = kUndefined;          ///< the motion's effective rate (after the sync)
  bool sync_applied = false;
  double sync_offset_change_ms = kUndefined;  ///< the offset the sync applied (0 when none)
  double sync_drift_ppm = kUndefined;         ///< the clock ratio applied, (ratio − 1) · 10⁶
  double lock_beat = kUndefined;              ///< the motion energy's lock to the beat, [0, 1]
  double lock_bar = kUndefined;               ///< and to its bar
  std::size_t beats_per_bar = 0;
  double evidence_p = kUndefined;             ///< keypose evidence: exact binomial p
  double observed_share = kUndefined;         ///< beats with a pause in their window
  double chance_share = kUndefined;           ///< the share expected by chance
  bool locked = false;                        ///< the keyposes are beat-locked beyond chance
  // The papers' alignment scores at 60 Hz (result.json → alignment; NaN where undefined).
  double bas_fact = kUndefined;               ///< Beat Align Score, FACT / AIST++ definition
  double bas_bailando = kUndefined;           ///< Beat Align Score, Bailando definition
  /// Keyposes whose nearest justifying pause candidate is within ±1 frame of the beat's frame.
  double keypose_candidate_within_1_frame_share = kUndefined;
  std::size_t warnings = 0;      ///< count of the analysis's warnings (result.json lists them)
  double wall_s = 0.0;           ///< time the analysis took (of the run that did it), s
  std::string inputs;            ///< the fingerprint resume compares (JSON text; docs/batch.md)
};

/// What a batch does to each item.
struct RunOptions {
  std::string out_dir;
  std::size_t jobs = 1;  ///< worker threads, ≥ 1
  bool force = false;    ///< rerun items already finished
  pipeline::AnalyzeSettings settings;  ///< the analysis options of every item (`keypose analyze`'s)
  report::OutputOptions outputs;       ///< what each item writes beside its results
  /// Called (under a lock, from the worker that finished it) once per item, in finishing order.
  std::function<void(const ItemRecord&)> on_item;
  /// Called once per item just before its analysis starts (not for resumed items); may be empty.
  std::function<void(const Item&)> on_start;
};

/// The fingerprint of an item under `options`: its paths, the size and modification time of its
/// files, every analysis and output option (JSON text). Equal fingerprints = nothing changed.
std::string fingerprint(const Item& item, const RunOptions& options);

/// What a rerun would do with an item.
enum class ItemState { missing, finished, changed, failed };
const char* to_string(ItemState state) noexcept;
/// The state of `item` in `options.out_dir` (reads DIR/<name>/item.json).
ItemState item_state(const Item& item, const RunOptions& options);

/// Runs every item (finished ones skipped unless `force`), `jobs` at a time; returns the records in
/// the order of `items`. Never throws for an item's error: it is recorded. Throws OptionError
/// for bad options (checked once before anything runs) and InputError when out_dir cannot be made.
/// Also removes staging folders that dead runs on this host left in out_dir/.keypose-batch/ (the
/// folder itself stays: tasks of a split run that share out_dir stage into it at the same time).
std::vector<ItemRecord> run(const std::vector<Item>& items, const RunOptions& options);

/// Analyses one item into out_dir/<name>/ (all or nothing), whatever its state.
ItemRecord run_item(const Item& item, const RunOptions& options);

/// Reads DIR/<name>/item.json back. Throws InputError naming the file.
ItemRecord read_record(const std::string& item_json_path);
/// The text of item.json.
std::string record_json(const ItemRecord& record);

/// Every record in the immediate sub-folders of `dirs` (those holding an item.json), sorted by
/// name. Throws InputError when a name appears in two folders (naming both) or a record is bad.
std::vector<ItemRecord> collect(const std::vector<std::string>& dirs);

}  // namespace keypose::batch
