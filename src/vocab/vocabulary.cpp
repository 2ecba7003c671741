#include "keypose/vocab/vocabulary.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>

#include "core/atomic_file_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::vocab {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

void Options::validate() const {
  if (!(same_pose_m > 0.0 && same_pose_m <= 1.0)) {
    throw OptionError("vocabulary same_pose_m: must be in (0, 1] m, got " +
                      std::to_string(same_pose_m));
  }
  if (max_classes < 1 || max_classes > 1000) {
    throw OptionError("vocabulary max_classes: must be in [1, 1000], got " +
                      std::to_string(max_classes));
  }
  if (!(pattern_share > 0.5 && pattern_share <= 1.0)) {
    throw OptionError("vocabulary pattern_share: must be in (0.5, 1], got " +
                      std::to_string(pattern_share));
  }
}

void Options::validate(std::size_t keyposes) const {
  validate();
  if (classes > keyposes) {
    throw OptionError("--classes: must be 0 (chosen from the data) or at most the " +
                      std::to_string(keyposes) + " keyposes, got " + std::to_string(classes));
  }
}

std::string class_label(std::size_t id) {
  if (id < 26) return std::string(1, static_cast<char>('A' + id));
  return "C" + std::to_string(id + 1);
}

std::vector<double> distances(std::span<const double> poses_m, std::size_t markers) {
  if (markers == 0) throw InputError("vocabulary: poses of 0 markers");
  const std::size_t dims = markers * 3;
  if (poses_m.size() % dims != 0) {
    throw InputError("vocabulary: " + std::to_string(poses_m.size()) +
                     " pose values are not a whole number of poses of " + std::to_string(markers) +
                     " markers × 3");
  }
  for (double v : poses_m) {
    if (!std::isfinite(v))
      throw InputError("vocabulary: a keypose pose has a missing (not finite) coordinate");
  }
  const std::size_t n = poses_m.size() / dims;
  std::vector<double> d(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double* a = poses_m.data() + i * dims;
    for (std::size_t j = i + 1; j < n; ++j) {
      const double* b = poses_m.data() + j * dims;
      double s = 0.0;
      for (std::size_t k = 0; k < dims; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
      d[i * n + j] = d[j * n + i] = std::sqrt(s / static_cast<double>(markers));
    }
  }
  return d;
}

// ---- Average linkage (nearest-neighbour chain: O(n²) time, the matrix updated in place) -------

Dendrogram average_linkage(std::span<const double> dist, std::size_t n) {
  if (dist.size() != n * n) {
    throw InputError("vocabulary: a distance matrix of " + std::to_string(dist.size()) +
                     " values for " + std::to_string(n) + " items (expected n²)");
  }
  Dendrogram out;
  out.n = n;
  if (n < 2) return out;
  std::vector<double> d(dist.begin(), dist.end());
  std::vector<std::size_t> size(n, 1);
  std::vector<bool> active(n, true);
  std::vector<std::size_t> leaf(n);  // a leaf of the cluster held in each slot
  std::iota(leaf.begin(), leaf.end(), 0);
  std::vector<std::size_t> chain;
  std::vector<Dendrogram::Merge> merges;
  while (merges.size() + 1 < n) {
    if (chain.empty()) {
      std::size_t first = 0;
      while (!active[first]) ++first;
      chain.push_back(first);
    }
    for (;;) {
      const std::size_t a = chain.back();
      const std::size_t prev = chain.size() >= 2 ? chain[chain.size() - 2] : n;
      std::size_t best = prev;
      double best_d = prev < n ? d[a * n + prev] : std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < n; ++j) {
        if (!active[j] || j == a) continue;
        if (d[a * n + j] < best_d) {
          best_d = d[a * n + j];
          best = j;
        }
      }
      if (best == prev) break;
      chain.push_back(best);
    }
    const std::size_t b = chain.back();
    chain.pop_back();
    const std::size_t a = chain.back();
    chain.pop_back();
    merges.push_back({leaf[a], leaf[b], d[a * n + b]});
    // Lance–Williams for average linkage: d(k, a ∪ b) = (|a| d(k, a) + |b| d(k, b)) / (|a| + |b|).
    const auto na = static_cast<double>(size[a]), nb = static_cast<double>(size[b]);
    for (std::size_t k = 0; k < n; ++k) {
      if (!active[k] || k == a || k == b) continue;
      const double v = (na * d[k * n + a] + nb * d[k * n + b]) / (na + nb);
      d[k * n + a] = d[a * n + k] = v;
    }
    size[a] += size[b];
    active[b] = false;
  }
  std::stable_sort(merges.begin(), merges.end(),
                   [](const auto& x, const auto& y) { return x.height_m < y.height_m; });
  out.merges = std::move(merges);
  return out;
}

std::vector<std::size_t> Dendrogram::cut(std::size_t k) const {
  assert(n == 0 || (k >= 1 && k <= n));
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t i = 0; i + k < n && i < merges.size(); ++i) {
    const std::size_t ra = find(merges[i].a), rb = find(merges[i].b);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  }
  std::vector<std::size_t> label(n), id_of(n, n);
  std::size_t next = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = find(i);
    if (id_of[r] == n) id_of[r] = next++;
    label[i] = id_of[r];
  }
  return label;
}

double silhouette(std::span<const double> dist, const std::vector<std::size_t>& labels) {
  const std::size_t n = labels.size();
  if (dist.size() != n * n)
    throw InputError("silhouette: distance matrix and labels disagree in size");
  const std::size_t k = n == 0 ? 0 : *std::max_element(labels.begin(), labels.end()) + 1;
  if (k < 2 || k >= n) return 0.0;
  std::vector<std::size_t> count(k, 0);
  for (std::size_t l : labels) ++count[l];
  double total = 0.0;
  std::vector<double> sum(k);
  for (std::size_t i = 0; i < n; ++i) {
    if (count[labels[i]] == 1) continue;  // a singleton's silhouette is 0
    std::fill(sum.begin(), sum.end(), 0.0);
    for (std::size_t j = 0; j < n; ++j) sum[labels[j]] += dist[i * n + j];
    const double a = sum[labels[i]] / static_cast<double>(count[labels[i]] - 1);
    double b = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < k; ++c) {
      if (c != labels[i] && count[c] > 0) b = std::min(b, sum[c] / static_cast<double>(count[c]));
    }
    const double m = std::max(a, b);
    total += m > 0.0 ? (b - a) / m : 0.0;
  }
  return total / static_cast<double>(n);
}

double adjusted_rand_index(const std::vector<std::size_t>& a, const std::vector<std::size_t>& b) {
  if (a.size() != b.size()) {
    throw InputError("adjusted_rand_index: labellings of " + std::to_string(a.size()) + " and " +
                     std::to_string(b.size()) + " items");
  }
  const std::size_t n = a.size();
  std::map<std::pair<std::size_t, std::size_t>, double> table;
  std::map<std::size_t, double> ra, rb;
  for (std::size_t i = 0; i < n; ++i) {
    table[{a[i], b[i]}] += 1.0;
    ra[a[i]] += 1.0;
    rb[b[i]] += 1.0;
  }
  auto c2 = [](double x) { return x * (x - 1.0) / 2.0; };
  double index = 0.0, sa = 0.0, sb = 0.0;
  for (const auto& [key, v] : table) index += c2(v);
  for (const auto& [key, v] : ra) sa += c2(v);
  for (const auto& [key, v] : rb) sb += c2(v);
  const double pairs = c2(static_cast<double>(n));
  if (pairs == 0.0) return 1.0;
  const double expected = sa * sb / pairs;
  const double max_index = 0.5 * (sa + sb);
  if (max_index == expected) return 1.0;  // both trivial (one cluster, or all singletons) alike
  return (index - expected) / (max_index - expected);
}

// ---- Pattern -----------------------------------------------------------------------------------

namespace {
std::string label_or_dot(int id) {
  return id < 0 ? std::string(".") : class_label(static_cast<std::size_t>(id));
}

// "A–H" when the cycle's classes are consecutive ids in order, else "A, C, D".
std::string labels_text(const std::vector<int>& cycle) {
  std::vector<int> ids;
  for (int c : cycle) {
    if (c >= 0 && std::find(ids.begin(), ids.end(), c) == ids.end()) ids.push_back(c);
  }
  if (ids.empty()) return "";
  bool consecutive = ids.size() >= 3;
  for (std::size_t i = 1; i < ids.size(); ++i)
    consecutive = consecutive && ids[i] == ids[i - 1] + 1;
  if (consecutive) return label_or_dot(ids.front()) + "–" + label_or_dot(ids.back());
  std::string s;
  for (std::size_t i = 0; i < ids.size(); ++i) s += (i ? ", " : "") + label_or_dot(ids[i]);
  return s;
}
}  // namespace

Pattern find_pattern(const std::vector<int>& seq, const Options& options) {
  options.validate();
  Pattern best;
  std::size_t first = 0;
  while (first < seq.size() && seq[first] < 0) ++first;
  std::size_t last = seq.size();
  while (last > first && seq[last - 1] < 0) --last;
  const std::size_t span = last - first;
  double best_share = 0.0;
  std::size_t best_period = 0;
  for (std::size_t p = 1; p * kMinRepeats <= span; ++p) {
    std::vector<int> cycle(p, -1);
    std::size_t explained = 0;
    for (std::size_t pos = 0; pos < p; ++pos) {
      std::map<int, std::size_t> votes;
      for (std::size_t i = first + pos; i < last; i += p) ++votes[seq[i]];
      std::size_t top = 0;
      for (const auto& [id, v] : votes) {
        if (v > top || (v == top && id >= 0 && cycle[pos] < 0)) {
          top = v;
          cycle[pos] = id;
        }
      }
      explained += top;
    }
    const double share = static_cast<double>(explained) / static_cast<double>(span);
    const bool has_pose = std::any_of(cycle.begin(), cycle.end(), [](int c) { return c >= 0; });
    if (!has_pose) continue;
    if (share > best_share) {
      best_share = share;
      best_period = p;
    }
    if (share >= options.pattern_share) {
      best.found = true;
      best.period_beats = p;
      best.share = share;
      best.first_beat = first;
      best.cycle = cycle;
      best.repeats = (span + p - 1) / p;
      for (std::size_t i = first; i < last; ++i) {
        const int e = cycle[(i - first) % p];
        if (seq[i] != e)
          best.exceptions.push_back({(i - first) % p, (i - first) / p + 1, i, e, seq[i]});
      }
      break;
    }
  }
  char buf[160];
  if (!best.found) {
    if (best_period == 0) {
      best.text = "no repeating pattern (too few beats with a keypose to see one repeat " +
                  std::to_string(kMinRepeats) + " times)";
    } else {
      std::snprintf(
          buf, sizeof buf,
          "no repeating pattern (the best period, %zu beats, explains %.0f %% of the beats)",
          best_period, 100.0 * best_share);
      best.text = buf;
    }
    return best;
  }
  std::set<int> distinct;
  for (int c : best.cycle) {
    if (c >= 0) distinct.insert(c);
  }
  std::snprintf(buf, sizeof buf, "%zu pose%s %s on a %zu-beat cycle, repeated %zu times (%.0f %%)",
                distinct.size(), distinct.size() == 1 ? "" : "s", labels_text(best.cycle).c_str(),
                best.period_beats, best.repeats, 100.0 * best.share);
  best.text = buf;
  constexpr std::size_t kExceptionsInText = 4;
  for (std::size_t i = 0; i < best.exceptions.size() && i < kExceptionsInText; ++i) {
    const auto& e = best.exceptions[i];
    const std::string at = " at repeat " + std::to_string(e.repeat);
    best.text += i == 0 ? "; " : ", ";
    if (e.expected >= 0 && e.found >= 0) {
      best.text += label_or_dot(e.expected) + " replaced by " + label_or_dot(e.found) + at;
    } else if (e.expected >= 0) {
      best.text += label_or_dot(e.expected) + " missing" + at;
    } else {
      best.text += label_or_dot(e.found) + " added" + at + " (beat " +
                   std::to_string(e.position + 1) + " of the cycle)";
    }
  }
  if (best.exceptions.size() > kExceptionsInText) {
    best.text += " and " + std::to_string(best.exceptions.size() - kExceptionsInText) + " more";
  }
  return best;
}

// ---- Build -------------------------------------------------------------------------------------

namespace {
void check_input(const Input& in) {
  const std::size_t n = in.keyposes();
  if (in.beat_index.size() != n || in.offset_ms.size() != n ||
      in.poses_m.size() != n * in.markers * 3) {
    throw InputError("vocabulary: " + std::to_string(n) + " keyposes but " +
                     std::to_string(in.beat_index.size()) + " beat indices, " +
                     std::to_string(in.offset_ms.size()) + " offsets and " +
                     std::to_string(in.poses_m.size()) + " pose values (expected keyposes × " +
                     std::to_string(in.markers) + " markers × 3)");
  }
  for (std::size_t b : in.beat_index) {
    if (b >= in.beats) {
      throw InputError("vocabulary: a keypose on beat " + std::to_string(b) + " of " +
                       std::to_string(in.beats) + " beats");
    }
  }
  if (in.beats_per_bar < 1) throw InputError("vocabulary: beats_per_bar must be at least 1");
}
}  // namespace

Result build(const Input& in, const Options& options) {
  check_input(in);
  const std::size_t n = in.keyposes();
  if (n >= 2) {
    options.validate(n);
  } else {
    options.validate();
  }
  Result r;
  r.same_pose_m = options.same_pose_m;
  r.beats_per_bar = in.beats_per_bar;
  std::vector<std::size_t> labels;
  std::vector<double> dist;
  if (n == 0) {
    r.chosen_by = "none";
    r.warnings.push_back("no keyposes: no pose vocabulary");
  } else {
    dist = distances(in.poses_m, in.markers);
    const Dendrogram tree = average_linkage(dist, n);
    for (const auto& m : tree.merges) r.merge_heights_m.push_back(m.height_m);
    const auto within = static_cast<std::size_t>(
        std::count_if(tree.merges.begin(), tree.merges.end(),
                      [&](const auto& m) { return m.height_m <= options.same_pose_m; }));
    r.classes_at_bound = n - within;
    std::size_t k = 0;
    if (n == 1) {
      k = 1;
      r.chosen_by = "single keypose";
      r.warnings.push_back("one keypose: a vocabulary of one class, no pattern");
      if (options.classes > 1) {
        r.warnings.push_back("--classes " + std::to_string(options.classes) +
                             " ignored: only one keypose");
      }
    } else if (options.classes != 0) {
      k = options.classes;
      r.chosen_by = "option";
    } else if (r.classes_at_bound == 1) {
      k = 1;
      r.chosen_by = "same-pose bound";
    } else {
      // The best silhouette among the cuts that never separate two groups closer than the
      // same-pose bound (K ≤ classes_at_bound: the cut at that height or above it) and K ≤ the cap.
      const std::size_t upper = std::min({options.max_classes, n - 1, r.classes_at_bound});
      const std::size_t lower = 2;
      r.chosen_by = "silhouette";
      if (upper < lower) {  // two keyposes apart, or a cap of 1: no silhouette to compare
        k = std::min(r.classes_at_bound, options.max_classes);
        r.chosen_by = "same-pose bound";
      }
      double best = -2.0;
      for (std::size_t c = lower; c <= upper; ++c) {
        const double sc = silhouette(dist, tree.cut(c));
        if (sc > best + 1e-12) {
          best = sc;
          k = c;
        }
      }
    }
    labels = tree.cut(k);
    r.silhouette = silhouette(dist, labels);
  }
  const std::size_t k = labels.empty() ? 0 : *std::max_element(labels.begin(), labels.end()) + 1;
  r.sequence = labels;
  r.classes.resize(k);
  for (std::size_t c = 0; c < k; ++c) {
    PoseClass& pc = r.classes[c];
    pc.id = c;
    pc.label = class_label(c);
    pc.bar_positions.assign(static_cast<std::size_t>(in.beats_per_bar), 0);
  }
  for (std::size_t i = 0; i < n; ++i) {
    PoseClass& pc = r.classes[labels[i]];
    pc.members.push_back(i);
    ++pc.bar_positions[in.beat_index[i] % static_cast<std::size_t>(in.beats_per_bar)];
  }
  for (PoseClass& pc : r.classes) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i : pc.members) {
      double s = 0.0;
      for (std::size_t j : pc.members) s += dist[i * n + j];
      if (s < best) {
        best = s;
        pc.medoid = i;
      }
    }
    pc.medoid_frame = in.frames[pc.medoid];
    double s2 = 0.0, offsets = 0.0;
    std::size_t with_offset = 0;
    for (std::size_t j : pc.members) {
      const double dj = dist[pc.medoid * n + j];
      s2 += dj * dj;
      pc.max_distance_m = std::max(pc.max_distance_m, dj);
      if (std::isfinite(in.offset_ms[j])) {
        offsets += in.offset_ms[j];
        ++with_offset;
      }
    }
    pc.spread_m =
        pc.members.size() > 1 ? std::sqrt(s2 / static_cast<double>(pc.members.size() - 1)) : 0.0;
    pc.mean_offset_ms = with_offset > 0 ? offsets / static_cast<double>(with_offset)
                                        : std::numeric_limits<double>::quiet_NaN();
  }
  r.beat_sequence.assign(in.beats, -1);
  for (std::size_t i = 0; i < n; ++i)
    r.beat_sequence[in.beat_index[i]] = static_cast<int>(labels[i]);
  for (int c : r.beat_sequence)
    r.beat_string += c < 0 ? "." : (c < 26 ? class_label(static_cast<std::size_t>(c)) : "*");
  if (n >= 2) {
    r.pattern = find_pattern(r.beat_sequence, options);
  } else {
    r.pattern.text = "no repeating pattern (fewer than 2 keyposes)";
  }
  return r;
}

Input input_from(const motion::Clip& clip, const keypose::Result& keyposes,
                 const std::vector<pause::Candidate>& candidates,
                 const std::vector<double>& beats_motion_s, int beats_per_bar,
                 reduce::PoseSpace space) {
  Input in;
  in.markers = clip.markers();
  in.beats = beats_motion_s.size();
  in.beats_per_bar = std::max(1, beats_per_bar);
  if (keyposes.keyposes.empty()) return in;
  const reduce::PoseFrames poses = reduce::pose_frames(clip, space);  // the PCA's own pose vectors
  for (const auto& k : keyposes.keyposes) {
    in.frames.push_back(k.frame);
    const auto row = poses.row(k.frame);
    in.poses_m.insert(in.poses_m.end(), row.begin(), row.end());
    const auto it = std::lower_bound(beats_motion_s.begin(), beats_motion_s.end(), k.beat_s);
    std::size_t b = static_cast<std::size_t>(it - beats_motion_s.begin());
    if (b == beats_motion_s.size() || (b > 0 && k.beat_s - beats_motion_s[b - 1] < *it - k.beat_s))
      --b;
    in.beat_index.push_back(beats_motion_s.empty() ? 0 : b);
    double offset = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t c : k.candidates) {
      const double o = (candidates[c].time_s - k.beat_s) * 1000.0;
      if (!std::isfinite(offset) || std::abs(o) < std::abs(offset)) offset = o;
    }
    in.offset_ms.push_back(offset);
  }
  if (in.beats == 0) in.beats = 1;
  return in;
}

// ---- JSON --------------------------------------------------------------------------------------

namespace {
ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

ordered_json pattern_json(const Pattern& p) {
  ordered_json ex = ordered_json::array();
  for (const auto& e : p.exceptions) {
    ex.push_back({{"position", e.position},
                  {"repeat", e.repeat},
                  {"beat", e.beat},
                  {"expected", e.expected < 0 ? ordered_json(nullptr) : ordered_json(e.expected)},
                  {"found", e.found < 0 ? ordered_json(nullptr) : ordered_json(e.found)}});
  }
  std::string cycle;
  for (int c : p.cycle)
    cycle += c < 0 ? "." : (c < 26 ? class_label(static_cast<std::size_t>(c)) : "*");
  return {{"found", p.found},           {"period_beats", p.period_beats},
          {"repeats", p.repeats},       {"share", num(p.share)},
          {"first_beat", p.first_beat}, {"cycle", cycle},
          {"exceptions", ex},           {"text", p.text}};
}

ordered_json result_json(const Result& r, const Input& in, bool with_poses) {
  ordered_json classes = ordered_json::array();
  for (const auto& c : r.classes) {
    classes.push_back({{"id", c.id},
                       {"label", c.label},
                       {"medoid", c.medoid},
                       {"medoid_frame", c.medoid_frame},
                       {"members", c.members},
                       {"count", c.members.size()},
                       {"spread_m", num(c.spread_m)},
                       {"max_distance_m", num(c.max_distance_m)},
                       {"bar_positions", c.bar_positions},
                       {"mean_offset_ms", num(c.mean_offset_ms)}});
  }
  ordered_json doc = {{"classes", classes},
                      {"sequence", r.sequence},
                      {"beat_sequence", r.beat_string},
                      {"chosen_by", r.chosen_by},
                      {"silhouette", num(r.silhouette)},
                      {"classes_at_bound", r.classes_at_bound},
                      {"same_pose_m", num(r.same_pose_m)},
                      {"beats_per_bar", r.beats_per_bar},
                      {"merge_heights_m", r.merge_heights_m},
                      {"pattern", pattern_json(r.pattern)},
                      {"warnings", r.warnings}};
  if (with_poses) {
    ordered_json offsets = ordered_json::array();
    for (double o : in.offset_ms) offsets.push_back(num(o));
    ordered_json poses = ordered_json::array();
    const std::size_t dims = in.markers * 3;
    for (std::size_t i = 0; i < in.keyposes(); ++i) {
      poses.push_back(
          std::vector<double>(in.poses_m.begin() + static_cast<std::ptrdiff_t>(i * dims),
                              in.poses_m.begin() + static_cast<std::ptrdiff_t>((i + 1) * dims)));
    }
    doc["beats"] = in.beats;
    doc["keypose_beats"] = in.beat_index;
    doc["keypose_offsets_ms"] = offsets;
    doc["keypose_poses_m"] = poses;
  }
  return doc;
}
}  // namespace

std::string to_json(const Result& result, const Input& input) {
  return result_json(result, input, true).dump();
}

std::string to_json(const Shared& s) {
  Input none;
  ordered_json doc = result_json(s.vocabulary, none, false);
  doc.erase("beat_sequence");
  doc.erase("pattern");
  doc.erase("beats_per_bar");
  ordered_json members_by_dance = ordered_json::array();
  for (const auto& c : s.vocabulary.classes) {
    ordered_json m = ordered_json::array();
    for (std::size_t i : c.members)
      m.push_back({{"dance", s.dance_of[i]}, {"keypose", s.index_in_dance[i]}});
    members_by_dance.push_back(m);
  }
  for (std::size_t c = 0; c < doc["classes"].size(); ++c) {
    doc["classes"][c]["medoid_dance"] = s.dance_of[s.vocabulary.classes[c].medoid];
    doc["classes"][c]["medoid_keypose"] = s.index_in_dance[s.vocabulary.classes[c].medoid];
    doc["classes"][c]["members_by_dance"] = members_by_dance[c];
  }
  ordered_json dances = ordered_json::array();
  for (const auto& d : s.dances) {
    dances.push_back({{"name", d.name},
                      {"keyposes", d.keyposes},
                      {"sequence", d.sequence},
                      {"beat_sequence", d.beat_string},
                      {"hit", d.hit},
                      {"missed", d.missed},
                      {"dropped_markers", d.dropped},
                      {"scale", num(d.scale)},
                      {"pattern", pattern_json(d.pattern)}});
  }
  ordered_json out = {{"keypose_version", ::keypose::version()},
                      {"markers", s.markers},
                      {"dances", dances},
                      {"vocabulary", doc},
                      {"warnings", s.warnings}};
  return out.dump(2) + "\n";
}

std::string write_shared(const Shared& shared, const std::string& out) {
  if (out.empty()) throw OptionError("--out: a file or folder is needed");
  std::error_code ec;
  const bool dir = fs::is_directory(out, ec) || out.ends_with('/');
  if (dir) {
    fs::create_directories(out, ec);
    if (ec) throw InputError(out + ": cannot create the folder: " + ec.message());
  }
  std::string path = dir ? (fs::path(out) / "vocabulary.json").string() : out;
  detail::write_file_atomically(path, to_json(shared));
  return path;
}

// ---- Several dances ----------------------------------------------------------------------------

Dance read_analysis(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir + ": not a folder (give the output folder of `keypose analyze`)");
  const fs::path path = fs::path(dir) / "result.json";
  std::ifstream f(path);
  if (!f)
    throw InputError(
        dir + ": not an analysis: no result.json (give the output folder of `keypose analyze`)");
  json doc;
  try {
    doc = json::parse(f);
  } catch (const json::exception& e) {
    throw InputError(path.string() + ": not valid JSON: " + e.what());
  }
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw InputError(path.string() + ": " + what);
  };
  need(doc.is_object() && doc.contains("keyposes") && doc.contains("input"),
       "not a keypose analysis (no \"keyposes\" or \"input\")");
  need(doc.contains("vocabulary") && doc["vocabulary"].is_object() &&
           doc["vocabulary"].contains("keypose_poses_m"),
       "has no vocabulary.keypose_poses_m (written by an older keypose: analyse the dance again)");
  try {
    Dance d;
    d.name = dir;
    d.names = doc.at("input").at("motion").at("names").get<std::vector<std::string>>();
    d.pose_space = doc.value("pose_space", std::string("heading"));
    const json& v = doc["vocabulary"];
    d.input.markers = d.names.size();
    d.input.beats = v.at("beats").get<std::size_t>();
    d.input.beats_per_bar = v.at("beats_per_bar").get<int>();
    d.input.beat_index = v.at("keypose_beats").get<std::vector<std::size_t>>();
    for (const auto& o : v.at("keypose_offsets_ms")) {
      d.input.offset_ms.push_back(o.is_null() ? std::numeric_limits<double>::quiet_NaN()
                                              : o.get<double>());
    }
    for (const auto& k : doc.at("keyposes"))
      d.input.frames.push_back(k.at("frame").get<std::size_t>());
    for (const auto& p : v.at("keypose_poses_m")) {
      need(p.size() == d.input.markers * 3, "vocabulary.keypose_poses_m: a pose of " +
                                                std::to_string(p.size()) + " values for " +
                                                std::to_string(d.input.markers) + " markers");
      for (const auto& x : p) d.input.poses_m.push_back(x.get<double>());
    }
    check_input(d.input);
    return d;
  } catch (const json::exception& e) {
    throw InputError(path.string() + ": unexpected content: " + e.what());
  } catch (const InputError& e) {
    throw InputError(path.string() + ": " + e.what());
  }
}

Shared build_shared(const std::vector<Dance>& dances, const Options& options) {
  options.validate();
  if (dances.empty()) throw InputError("vocabulary: no dances given");
  // A dance given twice would count its keyposes twice and make every class "shared".
  std::vector<std::string> given;
  for (const Dance& d : dances) {
    std::error_code ec;
    std::filesystem::path path = std::filesystem::absolute(d.name, ec);
    if (ec) path = d.name;
    const std::filesystem::path real = std::filesystem::weakly_canonical(path, ec);
    std::string key = (ec ? path : real).lexically_normal().string();
    if (!key.empty() && key.back() == '/') key.pop_back();
    const auto it = std::find(given.begin(), given.end(), key);
    if (it != given.end()) {
      throw InputError("vocabulary: " + d.name + " is given twice (as " +
                       dances[static_cast<std::size_t>(it - given.begin())].name +
                       "): give each analysis once");
    }
    given.push_back(std::move(key));
  }
  Shared s;
  for (const Dance& d : dances) {
    if (d.pose_space != dances.front().pose_space) {
      throw InputError("vocabulary: " + d.name + " was analysed in the " + d.pose_space +
                       " pose space and " + dances.front().name + " in the " +
                       dances.front().pose_space + " one: analyse them with the same --pose");
    }
  }
  if (dances.front().pose_space == "world") {
    s.warnings.push_back(
        "world pose space: the dancers' poses include where they stand on the floor, so the "
        "shared classes mix pose and place (analyse with --pose heading)");
  }
  // Markers in every dance, in the first dance's order.
  for (const auto& name : dances.front().names) {
    const bool everywhere = std::all_of(dances.begin(), dances.end(), [&](const Dance& d) {
      return std::find(d.names.begin(), d.names.end(), name) != d.names.end();
    });
    if (everywhere) s.markers.push_back(name);
  }
  if (s.markers.size() < 2) {
    throw InputError(
        "vocabulary: the dances share " + std::to_string(s.markers.size()) +
        " marker name(s); at least 2 are needed to compare poses (different skeletons?)");
  }
  const std::size_t m = s.markers.size();
  Input pooled;
  pooled.markers = m;
  pooled.beats_per_bar = dances.front().input.beats_per_bar;
  std::vector<std::vector<double>> poses(dances.size());
  std::vector<double> scales(dances.size(), 0.0);
  std::size_t beat_base = 0;
  for (std::size_t di = 0; di < dances.size(); ++di) {
    const Dance& d = dances[di];
    DanceHits h;
    h.name = d.name;
    h.keyposes = d.input.keyposes();
    std::vector<std::size_t> index;
    for (const auto& name : s.markers) {
      index.push_back(static_cast<std::size_t>(std::find(d.names.begin(), d.names.end(), name) -
                                               d.names.begin()));
    }
    for (const auto& name : d.names) {
      if (std::find(s.markers.begin(), s.markers.end(), name) == s.markers.end())
        h.dropped.push_back(name);
    }
    if (!h.dropped.empty()) {
      std::string list;
      for (std::size_t i = 0; i < h.dropped.size() && i < 8; ++i)
        list += (i ? ", " : "") + h.dropped[i];
      if (h.dropped.size() > 8) list += ", …";
      s.warnings.push_back(d.name + ": " + std::to_string(h.dropped.size()) +
                           " marker(s) not in every dance dropped: " + list);
    }
    for (std::size_t k = 0; k < h.keyposes; ++k) {
      const double* p = d.input.poses_m.data() + k * d.input.markers * 3;
      for (std::size_t j : index) poses[di].insert(poses[di].end(), p + j * 3, p + j * 3 + 3);
    }
    s.dances.push_back(std::move(h));
  }
  // Body size: the mean length of the "bones", the marker pairs whose distance varies least over
  // every dance's keyposes (coefficient of variation, its largest over the dances; the fifth of
  // the pairs with the lowest), so that the size does not depend on the poses a dancer hit.
  const std::size_t pairs = m * (m - 1) / 2;
  std::vector<double> worst_cv(pairs, 0.0);
  std::vector<std::vector<double>> pair_mean(dances.size(), std::vector<double>(pairs, 0.0));
  for (std::size_t di = 0; di < dances.size(); ++di) {
    const std::size_t kp = dances[di].input.keyposes();
    if (kp == 0) continue;
    std::size_t q = 0;
    for (std::size_t a = 0; a < m; ++a) {
      for (std::size_t b = a + 1; b < m; ++b, ++q) {
        double sum = 0.0, sum2 = 0.0;
        for (std::size_t k = 0; k < kp; ++k) {
          const double* p = poses[di].data() + k * m * 3;
          const double len = std::hypot(p[a * 3] - p[b * 3], p[a * 3 + 1] - p[b * 3 + 1],
                                        p[a * 3 + 2] - p[b * 3 + 2]);
          sum += len;
          sum2 += len * len;
        }
        const double mean = sum / static_cast<double>(kp);
        const double var = std::max(0.0, sum2 / static_cast<double>(kp) - mean * mean);
        pair_mean[di][q] = mean;
        const double cv =
            mean > 0.0 ? std::sqrt(var) / mean : std::numeric_limits<double>::infinity();
        worst_cv[q] = std::max(worst_cv[q], cv);
      }
    }
  }
  std::vector<std::size_t> order(pairs);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return worst_cv[x] < worst_cv[y]; });
  const std::size_t bones = std::max<std::size_t>(1, pairs / 5);
  double mean_scale = 0.0;
  std::size_t sized = 0;
  for (std::size_t di = 0; di < dances.size(); ++di) {
    if (dances[di].input.keyposes() == 0) continue;
    double len = 0.0;
    for (std::size_t i = 0; i < bones; ++i) len += pair_mean[di][order[i]];
    scales[di] = len / static_cast<double>(bones);
    if (scales[di] > 0.0) {
      mean_scale += scales[di];
      ++sized;
    }
  }
  mean_scale = sized > 0 ? mean_scale / static_cast<double>(sized) : 1.0;
  for (std::size_t di = 0; di < dances.size(); ++di) {
    const Dance& d = dances[di];
    const double f = scales[di] > 0.0 ? mean_scale / scales[di] : 1.0;
    s.dances[di].scale = f;
    for (double v : poses[di]) pooled.poses_m.push_back(v * f);
    for (std::size_t k = 0; k < d.input.keyposes(); ++k) {
      pooled.frames.push_back(d.input.frames[k]);
      pooled.beat_index.push_back(beat_base + d.input.beat_index[k]);
      pooled.offset_ms.push_back(d.input.offset_ms[k]);
      s.dance_of.push_back(di);
      s.index_in_dance.push_back(k);
    }
    beat_base += d.input.beats;
    if (d.input.keyposes() < 2) {
      s.warnings.push_back(d.name + (d.input.keyposes() == 0
                                         ? ": no keyposes: it adds nothing to the vocabulary"
                                         : ": one keypose: it adds little to the vocabulary"));
    }
  }
  pooled.beats = std::max<std::size_t>(beat_base, 1);
  if (pooled.keyposes() < 2) {
    throw InputError("vocabulary: the dances have " + std::to_string(pooled.keyposes()) +
                     " keypose(s) in all; at least 2 are needed for a vocabulary");
  }
  s.vocabulary = build(pooled, options);
  s.vocabulary.pattern = {};  // a pattern across dances means nothing; each dance has its own
  s.vocabulary.beat_sequence.clear();
  s.vocabulary.beat_string.clear();
  const std::size_t k = s.vocabulary.classes.size();
  for (std::size_t i = 0; i < pooled.keyposes(); ++i)
    s.dances[s.dance_of[i]].sequence.push_back(s.vocabulary.sequence[i]);
  for (std::size_t di = 0; di < dances.size(); ++di) {
    DanceHits& h = s.dances[di];
    std::vector<bool> seen(k, false);
    for (std::size_t c : h.sequence) seen[c] = true;
    for (std::size_t c = 0; c < k; ++c) (seen[c] ? h.hit : h.missed).push_back(c);
    std::vector<int> beats(std::max<std::size_t>(dances[di].input.beats, 1), -1);
    for (std::size_t j = 0; j < h.sequence.size(); ++j) {
      beats[dances[di].input.beat_index[j]] = static_cast<int>(h.sequence[j]);
    }
    for (int c : beats)
      h.beat_string += c < 0 ? "." : (c < 26 ? class_label(static_cast<std::size_t>(c)) : "*");
    if (h.sequence.size() >= 2) {
      h.pattern = find_pattern(beats, options);
    } else {
      h.pattern.text = "no repeating pattern (fewer than 2 keyposes)";
    }
  }
  return s;
}

}  // namespace keypose::vocab
