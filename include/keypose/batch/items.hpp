// What a batch runs: items (a name, a motion, its song), found in a folder by the pairing rule or
// listed in a CSV manifest (docs/batch.md gives both rules and the manifest's grammar).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace keypose::batch {

/// One analysis of a batch: DIR/<name>/ is written from `motion` and `audio`.
struct Item {
  std::string name;    ///< output folder name: [A-Za-z0-9._-]+, not starting with '.', unique in a plan
  std::string motion;  ///< dance folder or motion file (absolute or relative to the working folder)
  std::string audio;   ///< song; "" = the one the motion brings (a dance folder's audio.*)
  std::optional<double> audio_offset_s;  ///< song time of motion frame 0, s; unset = the run's option
  std::optional<double> rate_hz;         ///< frame rate override, Hz; unset = the run's option
  std::string asf;                       ///< AMC skeleton; "" = the run's option (or beside the .amc)
  std::string origin;  ///< where the item came from, for messages: "manifest.csv:7" or the path found
};

/// Motion extensions discovery takes (lower case; matched case-insensitively).
const std::vector<std::string>& motion_extensions();
/// Song extensions in the order the pairing rule prefers them (lower case).
const std::vector<std::string>& audio_extensions();

struct DiscoverOptions {
  /// Folders not to enter (absolute or relative): the batch's own output folder is added by the
  /// CLI so that a rerun never takes its results for input.
  std::vector<std::string> exclude;
  bool recursive = true;  ///< descend into sub-folders (and into symbolic links to folders)
};

/// An entry of the input folder that discovery passed over, and why: a symbolic link that loops,
/// that leads where an earlier item or folder already is, or that leads nowhere; a link to an
/// excluded folder. (Hidden entries, files that are not motion, and analysis outputs are passed
/// over without a word.)
struct Skipped {
  std::string path;    ///< the entry as found under the input folder
  std::string reason;  ///< "link loop: …", "duplicate target: …", "dangling link: …", …
};

/// The items a folder holds and what was skipped on the way.
struct Discovery {
  std::vector<Item> items;       ///< as discover() returns them
  std::vector<Skipped> skipped;  ///< in the order met
};

/// Finds the items under `dir` (docs/batch.md, "Discovery"): each dance folder (a folder holding
/// skeletons.json; not entered further) and each motion file (.c3d .bvh .amc .trc .csv), paired
/// with the song of the same stem beside it (.wav, else .flac, .ogg, .mp3). Hidden entries, the
/// excluded folders and folders holding a result.json (outputs of `keypose analyze`) are skipped.
/// Symbolic links are followed, real folders first: a link that leads back to a folder holding
/// it (a loop), to a folder, dance folder or file already taken by another path (a duplicate),
/// or to nothing (dangling) is skipped and listed in Discovery::skipped.
/// Names are the folder name or the file's stem; names that collide are made unique from the
/// relative path (`a/x.c3d` → `a__x.c3d`), then with `~2`, `~3`… in path order. Sorted by name.
/// Throws InputError when `dir` is not a readable folder.
Discovery discover_items(const std::string& dir, const DiscoverOptions& options = {});

/// discover_items(dir, options).items.
std::vector<Item> discover(const std::string& dir, const DiscoverOptions& options = {});

/// Reads a CSV manifest (docs/batch.md, "Manifest"): a header line naming the columns
/// (`name,motion` required; `audio`, `audio_offset_s`, `rate_hz`, `asf` optional, any order), one
/// item per line, `#` comment lines and blank lines skipped, RFC 4180 quotes. Relative paths are
/// relative to the manifest's folder. An empty `name` is the motion's stem (or folder name).
/// Throws InputError naming the file and line: unknown or duplicated column, wrong field count,
/// a number that does not parse, a bad or duplicated name, an empty motion field. A motion that
/// does not exist is not checked here: that item fails when it runs, the others go on.
std::vector<Item> read_manifest(const std::string& path);

/// The text of a manifest listing `items` (absolute paths; read_manifest reads it back equal).
std::string manifest_csv(const std::vector<Item>& items);

/// Throws InputError("<origin>: …") unless `name` is a valid item name (see Item::name).
void check_name(const std::string& name, const std::string& origin);

}  // namespace keypose::batch
