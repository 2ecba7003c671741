#include "keypose/batch/items.hpp"

#include <algorithm>
#include <cstdio>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

#include "core/atomic_file_internal.hpp"
#include "core/text_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/report/write.hpp"

namespace keypose::batch {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool is_motion_file(const fs::path& p) {
  const std::string ext = lower(p.extension().string());
  const auto& exts = motion_extensions();
  return std::find(exts.begin(), exts.end(), ext) != exts.end();
}

// The song of the same stem beside `motion`, by the preference of audio_extensions(); the
// extension is matched case-insensitively. "" when none.
std::string paired_song(const fs::path& motion) {
  const fs::path dir = motion.parent_path();
  const std::string stem = motion.stem().string();
  std::error_code ec;
  std::map<std::string, fs::path> by_ext;  // lower-case extension → first file (sorted by name)
  std::vector<fs::path> siblings;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& q = it->path();
    if (q.stem().string() != stem) continue;
    std::error_code fec;
    if (!fs::is_regular_file(q, fec)) continue;
    siblings.push_back(q);
  }
  std::sort(siblings.begin(), siblings.end());
  for (const auto& q : siblings) by_ext.emplace(lower(q.extension().string()), q);
  for (const auto& ext : audio_extensions()) {
    const auto it = by_ext.find(ext);
    if (it != by_ext.end()) return it->second.string();
  }
  return {};
}

std::string sanitize(const std::string& s) {
  std::string out;
  for (char c : s) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '.' || c == '_' || c == '-';
    out += ok ? c : '_';
  }
  while (!out.empty() && out.front() == '.') out.erase(out.begin());
  return out.empty() ? std::string("item") : out;
}

// Relative path → a name: separators become "__", other characters outside the set '_'.
std::string path_name(const fs::path& rel) {
  std::string out;
  for (const auto& part : rel) {
    if (!out.empty()) out += "__";
    out += sanitize(part.string());
  }
  return out;
}

struct Found {
  fs::path rel;  // relative to the discovered folder: the sort key and the collision name
  Item item;
};

void make_unique_names(std::vector<Found>& found) {
  std::sort(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.rel < b.rel; });
  std::map<std::string, std::size_t> count;
  for (const auto& f : found) ++count[f.item.name];
  for (auto& f : found) {
    if (count[f.item.name] > 1) f.item.name = path_name(f.rel);
  }
  std::set<std::string> used;
  for (auto& f : found) {
    std::string name = f.item.name;
    for (int k = 2; used.count(name) != 0; ++k) name = f.item.name + "~" + std::to_string(k);
    f.item.name = name;
    used.insert(name);
  }
}

// Fields of one CSV record (RFC 4180). Returns false when a quote is left open at the end of `line`
// (the record goes on on the next line).
bool split_csv(const std::string& line, std::vector<std::string>& fields, std::string& cur, bool& in_quotes) {
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          in_quotes = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"') {
      in_quotes = true;
    } else if (c == ',') {
      fields.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (in_quotes) {
    cur += '\n';
    return false;
  }
  fields.push_back(cur);
  cur.clear();
  return true;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

double parse_number(const std::string& text, const std::string& where, const std::string& column) {
  double v = 0.0;
  const char* first = text.data();
  const char* last = first + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last || !std::isfinite(v)) {
    throw InputError(where + ": column '" + column + "': expected a number, found '" + text + "'");
  }
  return v;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos && (s.empty() || (s.front() != ' ' && s.back() != ' ')) &&
      (s.empty() || s.front() != '#')) {
    return s;
  }
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

const std::vector<std::string>& motion_extensions() {
  static const std::vector<std::string> exts = {".c3d", ".bvh", ".amc", ".trc", ".csv", ".fbx", ".gltf", ".glb", ".dae"};
  return exts;
}

const std::vector<std::string>& audio_extensions() {
  static const std::vector<std::string> exts = {".wav", ".flac", ".ogg", ".mp3"};
  return exts;
}

void check_name(const std::string& name, const std::string& origin) {
  if (name.empty()) throw InputError(origin + ": empty item name");
  if (name.front() == '.') throw InputError(origin + ": item name '" + name + "' starts with '.'");
  for (char c : name) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '.' || c == '_' || c == '-' || c == '~';
    if (!ok) {
      throw InputError(origin + ": item name '" + name + "': only letters, digits and . _ - ~ are allowed");
    }
  }
  if (name == "summary.csv" || name == "summary.json" || name == "corpus.html") {
    throw InputError(origin + ": item name '" + name + "' is the name of a batch output");
  }
}

namespace {

// The canonical path of `p`, or `p` itself when it cannot be had (a folder that vanished).
fs::path real_path(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::canonical(p, ec);
  return ec ? p : c;
}

// True when `inner` is `outer` or lies inside it (both canonical).
bool is_within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

// The search of one input folder: real entries first, then the symbolic links met on the way
// (each followed once, in the order met), so that a folder reached both directly and through a
// link is taken at its real place.
class Search {
 public:
  Search(fs::path root, const DiscoverOptions& options)
      : root_(std::move(root)), options_(options) {
    for (const auto& e : options.exclude) {
      std::error_code eec;
      excluded_.push_back(fs::weakly_canonical(fs::absolute(fs::path(e), eec), eec));
    }
  }

  Discovery run() {
    if (io::is_dance_folder(root_.string())) {
      Item item{sanitize(root_.filename().string()), root_.string(), {}, {}, {}, {}, root_.string()};
      found_.push_back({root_.filename(), std::move(item)});
    } else {
      entered_.emplace(real_path(root_), root_);
      folders_.push_back(root_);
      while (!folders_.empty() || !links_.empty()) {
        while (!folders_.empty()) {
          const fs::path folder = folders_.back();
          folders_.pop_back();
          search(folder);
        }
        if (!links_.empty()) {
          const fs::path link = links_.front();
          links_.erase(links_.begin());
          follow(link);
        }
      }
    }
    make_unique_names(found_);
    Discovery d;
    d.items.reserve(found_.size());
    for (auto& f : found_) d.items.push_back(std::move(f.item));
    std::sort(d.items.begin(), d.items.end(),
              [](const Item& a, const Item& b) { return a.name < b.name; });
    d.skipped = std::move(skipped_);
    return d;
  }

 private:
  bool is_excluded(const fs::path& p) const {
    std::error_code cec;
    const fs::path c = fs::weakly_canonical(p, cec);
    return std::find(excluded_.begin(), excluded_.end(), c) != excluded_.end();
  }

  void skip(const fs::path& p, std::string reason) {
    skipped_.push_back({p.string(), std::move(reason)});
  }

  // Breadth by folder: each folder's entries sorted, so that messages and order are stable.
  void search(const fs::path& folder) {
    std::vector<fs::path> entries;
    std::error_code iec;
    for (fs::directory_iterator it(folder, iec), end; !iec && it != end; it.increment(iec)) {
      entries.push_back(it->path());
    }
    if (iec) throw InputError(folder.string() + ": cannot list the folder: " + iec.message());
    std::sort(entries.begin(), entries.end());
    for (const auto& p : entries) {
      const std::string fname = p.filename().string();
      if (fname.empty() || fname.front() == '.') continue;
      std::error_code sec;
      if (fs::is_symlink(fs::symlink_status(p, sec))) {
        links_.push_back(p);  // after the real entries
        continue;
      }
      take(p, p);
    }
  }

  // A link met in a search: followed to its target unless that loops, repeats or is missing.
  void follow(const fs::path& link) {
    std::error_code ec;
    const fs::path target = fs::read_symlink(link, ec);
    const std::string shown_target = ec ? std::string("?") : target.string();
    if (!fs::exists(link, ec)) {
      if (ec == std::errc::too_many_symbolic_link_levels) {
        skip(link, "link loop: links that lead to each other (→ " + shown_target + ")");
      } else if (ec && ec != std::errc::no_such_file_or_directory) {
        skip(link, "cannot follow the link (→ " + shown_target + "): " + ec.message());
      } else {
        skip(link, "dangling link: its target " + shown_target + " does not exist");
      }
      return;
    }
    const fs::path real = fs::canonical(link, ec);
    if (ec) {
      skip(link, "cannot follow the link (→ " + shown_target + "): " + ec.message());
      return;
    }
    if (fs::is_directory(real, ec)) {
      const fs::path real_parent = fs::canonical(link.parent_path(), ec);
      if (!ec && is_within(real_parent, real)) {
        skip(link, "link loop: it leads to " + real.string() + ", a folder that holds the link");
        return;
      }
      if (is_excluded(link)) {
        skip(link, "it leads to an excluded folder (the batch's --out): " + real.string());
        return;
      }
    }
    take(link, real);
  }

  // An entry, found at `p` (a real path, or a link), whose real place is `real`.
  void take(const fs::path& p, const fs::path& real) {
    const bool via_link = p != real;
    const std::string fname = p.filename().string();
    std::error_code sec;
    if (fs::is_directory(p, sec)) {
      if (!via_link && is_excluded(p)) return;
      const fs::path key = via_link ? real : real_path(p);
      const bool dance = io::is_dance_folder(p.string());
      if (!dance && fs::exists(p / "result.json", sec)) return;  // an analysis's output folder
      if (!dance && !options_.recursive) return;
      if (const auto it = entered_.find(key); it != entered_.end()) {
        skip(p, "duplicate target: " + key.string() + " is already " +
                    (dance ? "an item, found as " : "searched, as ") + it->second.string());
        return;
      }
      entered_.emplace(key, p);
      if (dance) {
        found_.push_back({p.lexically_relative(root_),
                          Item{sanitize(fname), p.string(), {}, {}, {}, {}, p.string()}});
      } else {
        folders_.push_back(p);
      }
      return;
    }
    if (!fs::is_regular_file(p, sec) || !is_motion_file(p)) return;
    const fs::path key = via_link ? real : real_path(p);
    if (const auto it = files_.find(key); it != files_.end()) {
      skip(p, "duplicate target: " + key.string() + " is already an item, found as " +
                  it->second.string());
      return;
    }
    files_.emplace(key, p);
    Item item{sanitize(p.stem().string()), p.string(), paired_song(p), {}, {}, {}, p.string()};
    found_.push_back({p.lexically_relative(root_), std::move(item)});
  }

  fs::path root_;
  const DiscoverOptions& options_;
  std::vector<fs::path> excluded_;
  std::vector<fs::path> folders_;         // to search
  std::vector<fs::path> links_;           // met, to follow once the real entries are taken
  std::map<fs::path, fs::path> entered_;  // real folder → the path it was taken at
  std::map<fs::path, fs::path> files_;    // real motion file → the path it was taken at
  std::vector<Found> found_;
  std::vector<Skipped> skipped_;
};

}  // namespace

Discovery discover_items(const std::string& dir, const DiscoverOptions& options) {
  std::error_code ec;
  const fs::path root = fs::absolute(fs::path(dir), ec).lexically_normal();
  if (ec || !fs::is_directory(root, ec)) throw InputError(dir + ": not a folder");
  return Search(root, options).run();
}

std::vector<Item> discover(const std::string& dir, const DiscoverOptions& options) {
  return discover_items(dir, options).items;
}

std::vector<Item> read_manifest(const std::string& path) {
  const std::string text = detail::without_bom(detail::read_file(path, detail::kSmallFileLimit));
  const fs::path base = fs::absolute(fs::path(path)).parent_path();
  const auto resolve = [&](const std::string& p) -> std::string {
    if (p.empty()) return p;
    const fs::path q(p);
    return q.is_absolute() ? q.lexically_normal().string() : (base / q).lexically_normal().string();
  };

  std::vector<std::string> columns;
  std::map<std::string, std::size_t> col;
  std::vector<Item> items;
  std::map<std::string, std::size_t> name_line;

  std::istringstream in(text);
  std::string line, cur;
  std::vector<std::string> fields;
  bool in_quotes = false;
  std::size_t line_no = 0, record_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!in_quotes) {
      if (trim(line).empty() || trim(line).front() == '#') continue;
      record_line = line_no;
      fields.clear();
    }
    if (!split_csv(line, fields, cur, in_quotes)) continue;
    const std::string where = path + ":" + std::to_string(record_line);
    if (columns.empty()) {
      static const std::set<std::string> known = {"name", "motion", "audio", "audio_offset_s", "rate_hz", "asf"};
      for (std::size_t i = 0; i < fields.size(); ++i) {
        const std::string c = lower(trim(fields[i]));
        if (known.count(c) == 0) {
          throw InputError(where + ": unknown column '" + trim(fields[i]) +
                           "' in the header (expected name, motion, audio, audio_offset_s, rate_hz, asf)");
        }
        if (!col.emplace(c, i).second) throw InputError(where + ": column '" + c + "' given twice");
        columns.push_back(c);
      }
      if (col.count("motion") == 0) {
        throw InputError(where + ": the header has no 'motion' column (expected e.g. name,motion,audio)");
      }
      continue;
    }
    if (fields.size() != columns.size()) {
      throw InputError(where + ": expected " + std::to_string(columns.size()) + " fields (" +
                       std::to_string(columns.size()) + " columns in the header), found " +
                       std::to_string(fields.size()));
    }
    const auto get = [&](const char* c) -> std::string {
      const auto it = col.find(c);
      return it == col.end() ? std::string() : trim(fields[it->second]);
    };
    // A path holds no control character: a NUL cannot be in one at all, and line breaks (which
    // a quoted field could carry) would not survive the manifest's own line endings.
    for (const char* c : {"motion", "audio", "asf"}) {
      const std::string v = get(c);
      const auto bad = std::find_if(v.begin(), v.end(), [](char ch) {
        return static_cast<unsigned char>(ch) < 0x20 && ch != '\t';
      });
      if (bad != v.end()) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(*bad)));
        throw InputError(where + ": the " + c + " field holds a control character (byte " + hex +
                         "): not a path");
      }
    }
    Item item;
    item.origin = where;
    item.motion = resolve(get("motion"));
    if (item.motion.empty()) throw InputError(where + ": the motion field is empty");
    item.audio = resolve(get("audio"));
    item.asf = resolve(get("asf"));
    if (const std::string v = get("audio_offset_s"); !v.empty()) item.audio_offset_s = parse_number(v, where, "audio_offset_s");
    if (const std::string v = get("rate_hz"); !v.empty()) item.rate_hz = parse_number(v, where, "rate_hz");
    item.name = get("name");
    if (item.name.empty()) {
      fs::path m = fs::path(item.motion);
      std::error_code ec;
      item.name = sanitize(fs::is_directory(m, ec) ? m.filename().string() : m.stem().string());
    }
    check_name(item.name, where);
    const auto [it, fresh] = name_line.emplace(item.name, record_line);
    if (!fresh) {
      throw InputError(where + ": item name '" + item.name + "' already used on line " + std::to_string(it->second));
    }
    items.push_back(std::move(item));
  }
  if (in_quotes) throw InputError(path + ":" + std::to_string(record_line) + ": a quoted field is not closed");
  if (columns.empty()) throw InputError(path + ": empty manifest (expected a header line such as name,motion,audio)");
  return items;
}

std::string manifest_csv(const std::vector<Item>& items) {
  std::string out = "name,motion,audio,audio_offset_s,rate_hz,asf\n";
  const auto abs = [](const std::string& p) {
    return p.empty() ? p : fs::absolute(fs::path(p)).lexically_normal().string();
  };
  for (const auto& it : items) {
    out += csv_field(it.name) + "," + csv_field(abs(it.motion)) + "," + csv_field(abs(it.audio)) + ",";
    if (it.audio_offset_s) out += report::number(*it.audio_offset_s);
    out += ",";
    if (it.rate_hz) out += report::number(*it.rate_hz);
    out += "," + csv_field(abs(it.asf)) + "\n";
  }
  return out;
}

}  // namespace keypose::batch
