// Pose vocabulary (beyond the paper; docs/method.md §8): the dance's keyposes clustered into
// recurring pose classes, the sequence of classes over the beats and its repeating pattern.
//
//   d(a, b)  = sqrt( (1/N) Σ_j ‖a_j − b_j‖² )       RMS over the N markers of the per-marker
//                                                   distance, in the PCA's pose space, metres
//   clusters = average-linkage agglomeration of d (UPGMA), cut at K classes
//   K        = --classes; else 1 when every merge stays within kSamePoseM (one pose); else the
//              best mean silhouette among the cuts 2 ≤ K ≤ min(K_s, kMaxAutoClasses), K_s the
//              number of classes at height kSamePoseM: a cut never separates two groups of
//              keyposes closer than the bound (the same pose)
//   medoid   = the member with the least summed distance to the others; spread = RMS distance
//              of the members to it
//   pattern  = the shortest period p (beats) whose per-position majority explains at least
//              kPatternShare of the beats between the first and the last keypose
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "keypose/keypose/select.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/reduce/pca.hpp"

namespace keypose::vocab {

/// Two keyposes closer than this (RMS over markers) can be the same pose: the demo's marker noise
/// (4 mm) and a dancer's repeat of a held figure stay well within it, while two figures that differ
/// by one limb raised (≈ 0.5 m at 4 of 23 markers → ≈ 0.2 m RMS) are far beyond it. Metres.
inline constexpr double kSamePoseM = 0.04;
/// Classes chosen automatically at most: the letters A–Z.
inline constexpr std::size_t kMaxAutoClasses = 26;
/// A period explains the sequence when its per-position majority matches this share of the beats.
inline constexpr double kPatternShare = 0.9;
/// A pattern must be seen at least this many times (two could be chance at every period).
inline constexpr std::size_t kMinRepeats = 3;

struct Options {
  /// Number of classes: 0 (default) = chosen from the data; else in [1, keyposes].
  std::size_t classes = 0;
  /// The same-pose bound of the automatic choice, metres; range (0, 1].
  double same_pose_m = kSamePoseM;
  /// Largest automatic K; range [1, 1000].
  std::size_t max_classes = kMaxAutoClasses;
  /// The pattern's explained share; range (0.5, 1].
  double pattern_share = kPatternShare;
  /// Throws OptionError naming the option and its range.
  void validate() const;
  /// validate() plus classes ≤ keyposes (OptionError naming --classes).
  void validate(std::size_t keyposes) const;
};

/// The keyposes to cluster: their poses in one pose space, and where they fall on the beats.
struct Input {
  std::size_t markers = 0;
  std::vector<double> poses_m;          ///< keyposes × markers × 3, pose space, metres
  std::vector<std::size_t> frames;      ///< per keypose: its frame
  std::vector<std::size_t> beat_index;  ///< per keypose: index of its beat in the motion's beats
  std::vector<double> offset_ms;  ///< per keypose: pause candidate time − beat time, ms (NaN: none)
  std::size_t beats = 0;          ///< beats in the motion (beat_index < beats)
  int beats_per_bar = 4;          ///< for the bar position of a member (beat index mod it)
  std::size_t keyposes() const noexcept { return frames.size(); }
};

/// One recurring pose.
struct PoseClass {
  std::size_t id = 0;      ///< 0 … K−1, in order of first appearance
  std::string label;       ///< "A", "B", … ("Z", then "C27", …)
  std::size_t medoid = 0;  ///< keypose index of the exemplar
  std::size_t medoid_frame = 0;
  std::vector<std::size_t> members;  ///< keypose indices, ascending
  double spread_m = 0.0;             ///< RMS distance of the members to the medoid
  double max_distance_m = 0.0;       ///< farthest member from the medoid
  std::vector<std::size_t>
      bar_positions;            ///< beats_per_bar counts: members on beat 1, 2, … of the bar
  double mean_offset_ms = 0.0;  ///< mean pause-minus-beat offset of its members (NaN: none)
};

/// A beat of the pattern where the dance did something else.
struct PatternException {
  std::size_t position = 0;  ///< beat within the cycle, 0 … period−1
  std::size_t repeat = 0;    ///< which repeat, 1-based
  std::size_t beat = 0;      ///< index into the motion's beats
  int expected = -1;         ///< class id the pattern has there (−1: no keypose)
  int found = -1;            ///< class id the dance has (−1: no keypose)
};

struct Pattern {
  bool found = false;
  std::size_t period_beats = 0;
  std::size_t repeats = 0;     ///< cycles spanned (the last may be partial)
  double share = 0.0;          ///< beats the pattern explains / beats spanned
  std::size_t first_beat = 0;  ///< where cycle 1 starts (the first keypose's beat)
  std::vector<int> cycle;      ///< class id per position (−1: no keypose)
  std::vector<PatternException> exceptions;
  std::string text;  ///< "8 poses A–H on a 12-beat cycle, repeated 11 times (99 %); …"
};

struct Result {
  std::vector<PoseClass> classes;
  std::vector<std::size_t> sequence;  ///< class id per keypose, keypose order
  std::vector<int> beat_sequence;     ///< class id per beat (−1: no keypose)
  std::string beat_string;            ///< the same as letters, '.' for none (classes ≤ 26)
  /// "option", "silhouette", "same-pose bound" (K = 1, or two keyposes), "single keypose" or
  /// "none"
  std::string chosen_by;
  double silhouette = 0.0;              ///< mean silhouette of the cut (0 for K = 1 or K = n)
  /// Classes left after every merge within same_pose_m: the most an automatic cut may have
  std::size_t classes_at_bound = 0;
  std::vector<double> merge_heights_m;  ///< the n − 1 merge heights, ascending (average linkage)
  double same_pose_m = 0.0;
  int beats_per_bar = 4;
  Pattern pattern;
  std::vector<std::string> warnings;
};

/// "A" … "Z", then "C27", "C28", …
std::string class_label(std::size_t id);

/// RMS-over-markers distance matrix (n × n, row-major) of n poses of `markers` markers each.
/// Throws InputError when poses_m.size() ≠ n · markers · 3 or a value is not finite.
std::vector<double> distances(std::span<const double> poses_m, std::size_t markers);

/// Average-linkage clustering of an n × n distance matrix.
struct Dendrogram {
  std::size_t n = 0;
  struct Merge {
    std::size_t a, b;  ///< clusters merged (0 … n−1 leaves, n + i the i-th merge)
    double height_m;
  };
  std::vector<Merge> merges;  ///< n − 1 merges, non-decreasing height
  /// Cluster of each item at K clusters (1 ≤ K ≤ n), ids 0 … K−1 in order of first item.
  std::vector<std::size_t> cut(std::size_t k) const;
};
Dendrogram average_linkage(std::span<const double> dist, std::size_t n);

/// Mean silhouette of a labelling (0 when K < 2 or K = n; a singleton's own is 0).
double silhouette(std::span<const double> dist, const std::vector<std::size_t>& labels);

/// The shortest period that explains `beat_sequence` (class per beat, −1 none); see the header.
Pattern find_pattern(const std::vector<int>& beat_sequence, const Options& options = {});

/// Adjusted Rand index of two labellings of the same items (Hubert & Arabie); 1 when both put
/// every item in one cluster or every item alone. Throws InputError on a size mismatch.
double adjusted_rand_index(const std::vector<std::size_t>& a, const std::vector<std::size_t>& b);

/// Clusters the keyposes of `input`. Fewer than 2 keyposes: the classes that exist (0 or 1) and a
/// warning, no pattern. Throws InputError on sizes that disagree, OptionError on bad options.
Result build(const Input& input, const Options& options = {});

/// The Input of one analysed dance: the keyposes' poses in `space` (reduce::pose_frames: the PCA's
/// own), their beats among `beats_motion_s`, and their nearest pause candidate's offset.
Input input_from(const motion::Clip& clip, const keypose::Result& keyposes,
                 const std::vector<pause::Candidate>& candidates,
                 const std::vector<double>& beats_motion_s, int beats_per_bar,
                 reduce::PoseSpace space);

// ---- Several dances of one choreography --------------------------------------------------------

/// One analysed dance, as read back from its result.json.
struct Dance {
  std::string name;                ///< the analysis folder
  std::vector<std::string> names;  ///< marker names
  Input input;
  std::string pose_space = "heading";  ///< the pose space of input.poses_m (result.json pose_space)
};

/// Reads an analysis folder written by `keypose analyze` (its result.json and the keypose poses in
/// its `vocabulary`). Throws InputError naming the folder when it is not one.
Dance read_analysis(const std::string& dir);

struct DanceHits {
  std::string name;
  std::size_t keyposes = 0;
  std::vector<std::size_t> sequence;  ///< shared class id per keypose of this dance
  std::vector<std::size_t> hit;       ///< ids of the classes it hits, ascending
  std::vector<std::size_t> missed;    ///< ids of the classes it never hits
  std::vector<std::string> dropped;   ///< its markers not common to every dance
  double scale = 1.0;                 ///< the size factor its poses were multiplied by
  std::string beat_string;
  Pattern pattern;
};

struct Shared {
  Result vocabulary;                 ///< over every dance's keyposes, dance after dance
  std::vector<std::string> markers;  ///< the common markers used
  std::vector<DanceHits> dances;
  std::vector<std::size_t> dance_of;  ///< per pooled keypose: its dance
  std::vector<std::size_t> index_in_dance;
  std::vector<std::string> warnings;
};

/// One shared vocabulary of several dances: markers matched by name (the ones not in every dance
/// dropped and listed), each dance scaled to the mean body size (the mean length of its "bones":
/// the fifth of the marker pairs whose distance varies least over the keyposes of every dance),
/// then all keyposes clustered together. Throws InputError when a dance is given twice, when the
/// dances share fewer than 2 markers, have fewer than 2 keyposes in all, or were analysed in
/// different pose spaces.
Shared build_shared(const std::vector<Dance>& dances, const Options& options = {});

/// result.json's `vocabulary` object (docs/output.md) of one dance, with its keypose poses.
std::string to_json(const Result& result, const Input& input);
/// The `keypose vocabulary` output (docs/output.md).
std::string to_json(const Shared& shared);
/// Writes to_json(shared) atomically to `out`: a file, or OUT/vocabulary.json when `out` is a
/// folder or ends with '/' (created). Returns the path written; throws InputError naming it.
std::string write_shared(const Shared& shared, const std::string& out);

}  // namespace keypose::vocab
