#include "keypose/batch/run.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <type_traits>
#include <utility>

#include "core/atomic_file_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/report/html.hpp"

namespace keypose::batch {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

constexpr const char* kStagingFolder = ".keypose-batch";
constexpr const char* kRecordFile = "item.json";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Json settings_json(const pipeline::AnalyzeSettings& s) {
  Json j = Json::object();
  s.for_each([&j](const char* name, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, std::optional<double>>) {
      j[name] = value ? Json(*value) : Json(nullptr);
    } else {
      j[name] = value;
    }
  });
  return j;
}

std::string absolute_text(const std::string& p) {
  if (p.empty()) return p;
  std::error_code ec;
  const fs::path a = fs::absolute(fs::path(p), ec);
  return ec ? p : a.lexically_normal().string();
}

Json file_facts(const fs::path& p) {
  std::error_code ec;
  Json j;
  j["path"] = p.string();
  const auto size = fs::file_size(p, ec);
  j["size"] = ec ? Json(nullptr) : Json(size);
  const auto t = fs::last_write_time(p, ec);
  // Nanoseconds since the Unix epoch (the file clock's own epoch is the library's choice).
  j["mtime_ns"] = ec ? Json(nullptr)
                     : Json(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::file_clock::to_sys(t).time_since_epoch())
                                .count());
  return j;
}

// The settings one item runs with: the run's, with what the item itself says.
pipeline::AnalyzeSettings item_settings(const Item& item, const RunOptions& options) {
  pipeline::AnalyzeSettings s = options.settings;
  if (!item.audio.empty()) s.audio = item.audio;
  if (item.audio_offset_s) s.audio_offset_s = item.audio_offset_s;
  if (item.rate_hz) s.rate_hz = *item.rate_hz;
  if (!item.asf.empty()) s.asf = item.asf;
  return s;
}

Json number_or_null(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
double number_from(const Json& j) { return j.is_number() ? j.get<double>() : kNaN; }

/// A count of an item record (absent: 0): a whole number from 0 to 2^53 (a double's exact
/// integers); anything else would be converted out of range.
std::size_t count_from(const Json& j, const char* key, const std::string& path) {
  constexpr std::uint64_t kMax = std::uint64_t{1} << 53;
  const auto it = j.find(key);
  if (it == j.end()) return 0;
  if (it->is_number_unsigned()) {
    const auto n = it->get<std::uint64_t>();
    if (n <= kMax) return static_cast<std::size_t>(n);
  } else if (it->is_number()) {
    const double x = it->get<double>();
    if (x >= 0.0 && x <= static_cast<double>(kMax) && x == std::floor(x)) {
      return static_cast<std::size_t>(x);
    }
  }
  throw InputError(path + ": " + key + " " + it->dump() +
                   ": expected a whole number from 0 to 2^53");
}

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "localhost";
  std::string h(buf);
  std::replace(h.begin(), h.end(), '@', '_');
  return h.empty() ? std::string("localhost") : h;
}

// out/.keypose-batch/<name>@<host>@<pid>@<n>: a name no item, host or other run shares.
fs::path staging_path(const fs::path& out, const std::string& name, const char* kind) {
  static std::atomic<unsigned> counter{0};
  return out / kStagingFolder /
         (name + "@" + kind + "@" + host_name() + "@" + std::to_string(::getpid()) + "@" + std::to_string(counter++));
}

// Staging folders of runs that are gone (same host, process no longer alive).
void remove_dead_staging(const fs::path& out) {
  const fs::path dir = out / kStagingFolder;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  const std::string me = host_name();
  std::vector<fs::path> dead;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string n = it->path().filename().string();
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (std::size_t at = n.find('@'); at != std::string::npos; at = n.find('@', start)) {
      parts.push_back(n.substr(start, at - start));
      start = at + 1;
    }
    parts.push_back(n.substr(start));
    if (parts.size() < 5) continue;
    const std::string& host = parts[parts.size() - 3];
    const std::string& pid_text = parts[parts.size() - 2];
    if (host != me) continue;
    long pid = 0;
    try {
      pid = std::stol(pid_text);
    } catch (const std::exception&) {
      continue;
    }
    if (pid <= 0) continue;
    const bool alive = ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH;
    if (!alive) dead.push_back(it->path());
  }
  for (const auto& p : dead) {
    std::error_code rec;
    fs::remove_all(p, rec);
  }
}

// Moves the finished `staging` folder to `target`, replacing an earlier one.
void place(const fs::path& staging, const fs::path& target, const fs::path& out, const std::string& name) {
  std::error_code ec;
  if (fs::exists(target, ec)) {
    const fs::path old = staging_path(out, name, "old");
    fs::rename(target, old, ec);
    if (ec) throw InputError(target.string() + ": cannot move the earlier output aside: " + ec.message());
    fs::rename(staging, target, ec);
    if (ec) {
      std::error_code back;
      fs::rename(old, target, back);
      throw InputError(target.string() + ": cannot move the finished output into place: " + ec.message());
    }
    fs::remove_all(old, ec);
    return;
  }
  fs::rename(staging, target, ec);
  if (ec) throw InputError(target.string() + ": cannot move the finished output into place: " + ec.message());
}

void fill_from(ItemRecord& r, const pipeline::AnalyzeResult& a) {
  r.audio = a.audio.path;
  r.frames = a.clip.frames();
  r.duration_s = a.clip.rate_hz() > 0 ? static_cast<double>(a.clip.frames()) / a.clip.rate_hz() : 0.0;
  r.tempo_bpm = a.beats.tempo_bpm;
  r.beats = a.beats_motion_s.size();
  r.keyposes = a.keyposes.keyposes.size();
  // The dimension the keypose and uniform bases were compared at (below the one asked when the
  // keyposes determine fewer components: the errors and their ratio are at this one).
  r.dim = a.reduction.keypose ? a.reduction.keypose->dim : a.reduction.dim;
  r.warnings = a.warnings.size();
  r.tempo_music_bpm = a.level.tempo_music_bpm;
  r.rate_hz = a.clip.rate_hz();
  r.sync_applied = a.sync.applied;
  r.sync_offset_change_ms = (a.sync.used.offset_s - a.sync.given.offset_s) * 1000.0;
  r.sync_drift_ppm = (a.sync.used.rate_ratio - 1.0) * 1e6;
  r.lock_beat = a.sync.measure.beat.lock;
  r.lock_bar = a.sync.measure.bar.lock;
  r.beats_per_bar = static_cast<std::size_t>(a.sync.measure.bar.beats_per_cycle);
  r.evidence_p = a.evidence.p_value;
  r.observed_share = a.evidence.observed_share;
  r.chance_share = a.evidence.chance_share;
  r.locked = a.evidence.locked;
  r.bas_fact = a.alignment.fact.score.value_or(kNaN);
  r.bas_bailando = a.alignment.bailando.score.value_or(kNaN);
  r.keypose_candidate_within_1_frame_share = a.keypose_candidates.share;
  const auto* kb = a.reduction.keypose.get();
  const auto* ub = a.reduction.uniform.get();
  for (std::size_t d = 0; d < 5; ++d) {
    r.rho_keypose[d] = kb != nullptr ? kb->contribution[d] : kNaN;
    r.rho_uniform[d] = ub != nullptr ? ub->contribution[d] : kNaN;
  }
  r.error_keypose_m = kb != nullptr ? kb->errors.error_total_m : kNaN;
  r.error_uniform_m = ub != nullptr ? ub->errors.error_total_m : kNaN;
  r.error_ratio = (kb != nullptr && ub != nullptr && r.error_keypose_m > 0.0)
                      ? (r.error_uniform_m - r.error_keypose_m) / r.error_keypose_m
                      : kNaN;
}

}  // namespace

std::string fingerprint(const Item& item, const RunOptions& options) {
  const pipeline::AnalyzeSettings s = item_settings(item, options);
  Json j;
  j["keypose_version"] = ::keypose::version();
  j["motion"] = absolute_text(item.motion);
  pipeline::AnalyzeSettings paths = s;
  paths.audio = absolute_text(s.audio);
  paths.asf = absolute_text(s.asf);
  paths.weights = absolute_text(s.weights);
  j["settings"] = settings_json(paths);
  j["outputs"] = {{"report", options.outputs.html ? "html" : "none"},
                  {"report_audio", report::to_string(options.outputs.html_options.audio)},
                  {"figures", options.outputs.svg_figures ? "svg" : "none"}};
  Json files = Json::array();
  std::error_code ec;
  const fs::path m(j["motion"].get<std::string>());
  if (fs::is_directory(m, ec)) {
    std::vector<fs::path> inside;
    for (fs::directory_iterator it(m, ec), end; !ec && it != end; it.increment(ec)) {
      std::error_code fec;
      if (fs::is_regular_file(it->path(), fec)) inside.push_back(it->path());
    }
    std::sort(inside.begin(), inside.end());
    for (const auto& p : inside) files.push_back(file_facts(p));
  } else {
    files.push_back(file_facts(m));
  }
  for (const std::string* p : {&paths.audio, &paths.asf, &paths.weights}) {
    if (!p->empty()) files.push_back(file_facts(*p));
  }
  j["files"] = std::move(files);
  return j.dump();
}

const char* to_string(ItemState state) noexcept {
  switch (state) {
    case ItemState::missing: return "new";
    case ItemState::finished: return "finished";
    case ItemState::changed: return "changed";
    case ItemState::failed: return "failed";
  }
  return "?";
}

ItemState item_state(const Item& item, const RunOptions& options) {
  const fs::path record = fs::path(options.out_dir) / item.name / kRecordFile;
  std::error_code ec;
  if (!fs::exists(record, ec)) return ItemState::missing;
  ItemRecord r;
  try {
    r = read_record(record.string());
  } catch (const InputError&) {
    return ItemState::changed;
  }
  if (r.status != "ok") return ItemState::failed;
  const Json stored = Json::parse(r.inputs, nullptr, false);
  const Json now = Json::parse(fingerprint(item, options), nullptr, false);
  return stored == now ? ItemState::finished : ItemState::changed;
}

std::string record_json(const ItemRecord& r) {
  Json j;
  j["keypose_version"] = ::keypose::version();
  j["name"] = r.name;
  j["status"] = r.status;
  j["error"] = r.error;
  j["error_kind"] = r.error_kind;
  j["motion"] = r.motion;
  j["audio"] = r.audio;
  j["frames"] = r.frames;
  j["duration_s"] = r.duration_s;
  j["tempo_bpm"] = r.tempo_bpm;
  j["beats"] = r.beats;
  j["keyposes"] = r.keyposes;
  j["dim"] = r.dim;
  Json kp = Json::array(), un = Json::array();
  for (std::size_t d = 0; d < 5; ++d) {
    kp.push_back(number_or_null(r.rho_keypose[d]));
    un.push_back(number_or_null(r.rho_uniform[d]));
  }
  j["rho_keypose"] = std::move(kp);
  j["rho_uniform"] = std::move(un);
  j["error_keypose_m"] = number_or_null(r.error_keypose_m);
  j["error_uniform_m"] = number_or_null(r.error_uniform_m);
  j["error_ratio"] = number_or_null(r.error_ratio);
  j["tempo_music_bpm"] = number_or_null(r.tempo_music_bpm);
  j["rate_hz"] = number_or_null(r.rate_hz);
  j["sync_applied"] = r.sync_applied;
  j["sync_offset_change_ms"] = number_or_null(r.sync_offset_change_ms);
  j["sync_drift_ppm"] = number_or_null(r.sync_drift_ppm);
  j["lock_beat"] = number_or_null(r.lock_beat);
  j["lock_bar"] = number_or_null(r.lock_bar);
  j["beats_per_bar"] = r.beats_per_bar;
  j["evidence_p"] = number_or_null(r.evidence_p);
  j["observed_share"] = number_or_null(r.observed_share);
  j["chance_share"] = number_or_null(r.chance_share);
  j["locked"] = r.locked;
  j["bas_fact"] = number_or_null(r.bas_fact);
  j["bas_bailando"] = number_or_null(r.bas_bailando);
  j["keypose_candidate_within_1_frame_share"] = number_or_null(r.keypose_candidate_within_1_frame_share);
  j["warnings"] = r.warnings;
  j["wall_s"] = r.wall_s;
  j["inputs"] = r.inputs.empty() ? Json(nullptr) : Json::parse(r.inputs, nullptr, false);
  return j.dump(2) + "\n";
}

ItemRecord read_record(const std::string& path) {
  const std::string text = detail::read_file(path, detail::kSmallFileLimit);
  const Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw InputError(path + ": not a JSON object (an item record)");
  ItemRecord r;
  try {
    r.name = j.at("name").get<std::string>();
    r.status = j.at("status").get<std::string>();
    r.error = j.value("error", std::string());
    r.error_kind = j.value("error_kind", std::string());
    r.motion = j.value("motion", std::string());
    r.audio = j.value("audio", std::string());
    r.frames = count_from(j, "frames", path);
    r.duration_s = j.value("duration_s", 0.0);
    r.tempo_bpm = j.value("tempo_bpm", 0.0);
    r.beats = count_from(j, "beats", path);
    r.keyposes = count_from(j, "keyposes", path);
    r.dim = count_from(j, "dim", path);
    const Json& kp = j.at("rho_keypose");
    const Json& un = j.at("rho_uniform");
    if (!kp.is_array() || kp.size() != 5 || !un.is_array() || un.size() != 5) {
      throw InputError(path + ": rho_keypose and rho_uniform must be arrays of 5");
    }
    for (std::size_t d = 0; d < 5; ++d) {
      r.rho_keypose[d] = number_from(kp[d]);
      r.rho_uniform[d] = number_from(un[d]);
    }
    r.error_keypose_m = number_from(j.at("error_keypose_m"));
    r.error_uniform_m = number_from(j.at("error_uniform_m"));
    r.error_ratio = number_from(j.at("error_ratio"));
    // The clock and the evidence (absent from the records of older versions: undefined).
    const auto optional_number = [&](const char* key) {
      const auto it = j.find(key);
      return it == j.end() ? kNaN : number_from(*it);
    };
    r.tempo_music_bpm = optional_number("tempo_music_bpm");
    r.rate_hz = optional_number("rate_hz");
    r.sync_applied = j.value("sync_applied", false);
    r.sync_offset_change_ms = optional_number("sync_offset_change_ms");
    r.sync_drift_ppm = optional_number("sync_drift_ppm");
    r.lock_beat = optional_number("lock_beat");
    r.lock_bar = optional_number("lock_bar");
    r.beats_per_bar = j.contains("beats_per_bar") ? count_from(j, "beats_per_bar", path) : 0;
    r.evidence_p = optional_number("evidence_p");
    r.observed_share = optional_number("observed_share");
    r.chance_share = optional_number("chance_share");
    r.locked = j.value("locked", false);
    r.bas_fact = optional_number("bas_fact");
    r.bas_bailando = optional_number("bas_bailando");
    r.keypose_candidate_within_1_frame_share = optional_number("keypose_candidate_within_1_frame_share");
    r.warnings = count_from(j, "warnings", path);
    r.wall_s = j.value("wall_s", 0.0);
    const Json& in = j.at("inputs");
    r.inputs = in.is_null() ? std::string() : in.dump();
  } catch (const Json::exception& e) {
    throw InputError(path + ": not an item record: " + e.what());
  }
  if (r.status != "ok" && r.status != "failed") {
    throw InputError(path + ": status '" + r.status + "': expected ok or failed");
  }
  return r;
}

ItemRecord run_item(const Item& item, const RunOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path out(options.out_dir);
  ItemRecord r;
  r.name = item.name;
  r.motion = item.motion;
  r.inputs = fingerprint(item, options);
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const auto fail = [&](const char* kind, const std::string& message) {
    r = ItemRecord{};
    r.name = item.name;
    r.motion = item.motion;
    r.inputs = fingerprint(item, options);
    r.status = "failed";
    r.error_kind = kind;
    r.error = message;
  };
  const fs::path staging = staging_path(out, item.name, "new");
  std::error_code mkdir_ec;
  fs::create_directories(staging.parent_path(), mkdir_ec);  // in case it was removed since run() began
  try {
    const pipeline::AnalyzeSettings s = item_settings(item, options);
    const pipeline::AnalyzeOptions base = s.options();
    base.validate();
    // One item, one core: the motion is read, then the song tracked (no pipeline::load_inputs
    // overlap), and the song decoded on the thread that computes its onsets (no decoding
    // thread), so that --jobs N, or a scheduler's one CPU per task, means what it says.
    motion::Clip clip = pipeline::load_motion(item.motion, base.read, base.prepare);
    pipeline::AnalyzeOptions o = s.options_for(clip);
    o.beat.decode_thread = false;
    o.reduce.keep_reconstructions = options.outputs.html;  // the player's side views
    const pipeline::AnalyzeResult result = pipeline::analyze(std::move(clip), o);
    r.status = "ok";
    fill_from(r, result);
    r.wall_s = elapsed();
    report::write_analysis(result, staging.string(), {{kRecordFile, record_json(r)}}, options.outputs);
    place(staging, out / item.name, out, item.name);
    return r;
  } catch (const InputError& e) {
    fail("input", e.what());
  } catch (const OptionError& e) {
    fail("option", e.what());
  } catch (const std::bad_alloc&) {
    fail("internal", item.motion + ": out of memory");
  } catch (const std::exception& e) {
    fail("internal", item.motion + ": internal error: " + e.what());
  }
  std::error_code ec;
  fs::remove_all(staging, ec);
  r.wall_s = elapsed();
  try {
    report::write_files(staging.string(), {{kRecordFile, record_json(r)}});
    place(staging, out / item.name, out, item.name);
  } catch (const std::exception& e) {
    r.error += std::string(" (and its record could not be written: ") + e.what() + ")";
    fs::remove_all(staging, ec);
  }
  return r;
}

std::vector<ItemRecord> run(const std::vector<Item>& items, const RunOptions& options) {
  if (options.jobs < 1) throw OptionError("--jobs: must be at least 1");
  if (options.out_dir.empty()) throw OptionError("--out: an output folder is needed");
  {
    // Options are the same for every item: a bad one is a usage error before anything runs.
    const pipeline::AnalyzeOptions o = options.settings.options();
    o.validate();
    // The upper bound of d is 3 × the markers of each motion: checked per item.
    if (o.reduce.dim < 1) throw OptionError("--dim: must be at least 1, got 0");
  }
  for (const auto& it : items) check_name(it.name, it.origin.empty() ? it.motion : it.origin);
  const fs::path out(options.out_dir);
  std::error_code ec;
  fs::create_directories(out / kStagingFolder, ec);
  if (ec || !fs::is_directory(out, ec)) {
    throw InputError(options.out_dir + ": cannot create the output folder: " + ec.message());
  }
  remove_dead_staging(out);

  // Longest first (by the size of the motion's files): the last item to finish is a short one,
  // so that the workers stay busy to the end. Records stay in the order of `items`.
  std::vector<std::size_t> order(items.size());
  std::vector<std::uintmax_t> size(items.size(), 0);
  for (std::size_t i = 0; i < items.size(); ++i) {
    order[i] = i;
    std::error_code sec;
    const fs::path m(items[i].motion);
    if (fs::is_directory(m, sec)) {
      size[i] = fs::file_size(m / "skeletons.json", sec);
      if (sec) size[i] = 0;
    } else {
      size[i] = fs::file_size(m, sec);
      if (sec) size[i] = 0;
    }
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return size[a] > size[b]; });

  std::vector<ItemRecord> records(items.size());
  std::atomic<std::size_t> next{0};
  std::mutex lock;
  const auto work = [&] {
    for (std::size_t k = next++; k < order.size(); k = next++) {
      const Item& item = items[order[k]];
      ItemRecord rec;
      bool resumed = false;
      if (!options.force && item_state(item, options) == ItemState::finished) {
        try {
          rec = read_record((out / item.name / kRecordFile).string());
          rec.resumed = resumed = true;
        } catch (const InputError&) {
          resumed = false;  // gone or rewritten since item_state read it: run it
        }
      }
      if (!resumed) {
        if (options.on_start) {
          const std::lock_guard<std::mutex> g(lock);
          options.on_start(item);
        }
        rec = run_item(item, options);
      }
      const std::lock_guard<std::mutex> g(lock);
      records[order[k]] = rec;
      if (options.on_item) options.on_item(records[order[k]]);
    }
  };
  const std::size_t workers = std::min(options.jobs, std::max<std::size_t>(items.size(), 1));
  std::vector<std::thread> pool;
  pool.reserve(workers > 0 ? workers - 1 : 0);
  for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  return records;
}

std::vector<ItemRecord> collect(const std::vector<std::string>& dirs) {
  std::vector<ItemRecord> records;
  std::map<std::string, std::string> where;
  std::map<fs::path, std::string> given;  // each folder once, however it is spelt
  for (const auto& d : dirs) {
    std::error_code ec;
    if (!fs::is_directory(d, ec)) throw InputError(d + ": not a folder");
    const fs::path canonical = fs::weakly_canonical(fs::path(d), ec);
    const auto [first, new_folder] = given.emplace(ec ? fs::path(d).lexically_normal() : canonical, d);
    if (!new_folder) {
      throw OptionError("merge: " + d + " is given twice" + (first->second == d ? "" : " (also as " + first->second + ")"));
    }
    std::vector<fs::path> subs;
    for (fs::directory_iterator it(d, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string n = it->path().filename().string();
      std::error_code sec;
      if (n.empty() || n.front() == '.' || !fs::is_directory(it->path(), sec)) continue;
      if (fs::exists(it->path() / kRecordFile, sec)) subs.push_back(it->path());
    }
    if (ec) throw InputError(d + ": cannot list the folder: " + ec.message());
    std::sort(subs.begin(), subs.end());
    for (const auto& s : subs) {
      ItemRecord r = read_record((s / kRecordFile).string());
      const auto [it, fresh] = where.emplace(r.name, s.string());
      if (!fresh) {
        throw InputError(s.string() + ": item '" + r.name + "' is also in " + it->second +
                         " (split runs must not share item names)");
      }
      records.push_back(std::move(r));
    }
  }
  std::sort(records.begin(), records.end(), [](const ItemRecord& a, const ItemRecord& b) { return a.name < b.name; });
  return records;
}

}  // namespace keypose::batch
