#include "keypose/io/motion_file.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "core/text_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/io/amc.hpp"
#include "keypose/io/animation.hpp"
#include "keypose/io/bvh.hpp"
#include "keypose/io/c3d.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/io/trc.hpp"

namespace keypose::io {

namespace fs = std::filesystem;

namespace {

constexpr double kMaxRate_hz = 10000.0;    // ReadOptions::rate_hz range
constexpr double kAmcDefaultRate_hz = 120.0;  // CMU's capture rate
constexpr const char* kSupported =
    "a dance folder (with skeletons.json), .c3d, .bvh, .amc (with its .asf), .trc, .csv, .fbx, "
    ".gltf, .glb or .dae";

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

nlohmann::ordered_json finite_or_null(double x) {
  return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr);
}

}  // namespace

const char* to_string(MotionFormat format) noexcept {
  switch (format) {
    case MotionFormat::dance_folder: return "dance-folder";
    case MotionFormat::c3d: return "c3d";
    case MotionFormat::bvh: return "bvh";
    case MotionFormat::amc: return "amc";
    case MotionFormat::trc: return "trc";
    case MotionFormat::csv: return "csv";
    case MotionFormat::fbx: return "fbx";
    case MotionFormat::gltf: return "gltf";
    case MotionFormat::collada: return "collada";
  }
  return "?";
}

bool is_animation_format(MotionFormat format) noexcept {
  return format == MotionFormat::fbx || format == MotionFormat::gltf || format == MotionFormat::collada;
}

MotionFormat detect_format(const std::string& path) {
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    if (is_dance_folder(path)) return MotionFormat::dance_folder;
    throw InputError(path + ": a folder without skeletons.json is not a motion; expected " + kSupported);
  }
  if (p.filename() == "skeletons.json") return MotionFormat::dance_folder;
  const std::string ext = lower_extension(p);
  if (ext == ".c3d") return MotionFormat::c3d;
  if (ext == ".bvh") return MotionFormat::bvh;
  if (ext == ".amc") return MotionFormat::amc;
  if (ext == ".trc") return MotionFormat::trc;
  if (ext == ".csv") return MotionFormat::csv;
  if (ext == ".fbx") return MotionFormat::fbx;
  if (ext == ".gltf" || ext == ".glb") return MotionFormat::gltf;
  if (ext == ".dae") return MotionFormat::collada;
  throw InputError(path + ": unsupported motion format" +
                   (ext.empty() ? std::string(" (no extension)") : " \"" + ext + "\"") +
                   "; supported: " + kSupported);
}

void ReadOptions::validate() const {
  if (!(rate_hz >= 0.0 && rate_hz <= kMaxRate_hz)) {
    std::ostringstream ss;
    ss << "rate_hz: must be 0 (the file's) or in (0, " << kMaxRate_hz << "] Hz, got " << rate_hz;
    throw OptionError(ss.str());
  }
}

namespace {

// The format of `path` once the options are valid for it: it exists, and an ASF goes with an AMC.
MotionFormat checked_format(const std::string& path, const ReadOptions& options) {
  options.validate();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file or folder");
  const MotionFormat format = detect_format(path);
  if (!options.asf_path.empty() && format != MotionFormat::amc) {
    throw OptionError("asf_path: a skeleton file goes with an .amc motion, not with " + path);
  }
  if (!options.take.empty() && !is_animation_format(format)) {
    throw OptionError("take: an animation is chosen in an .fbx, .gltf, .glb or .dae file, not in " + path);
  }
  return format;
}

}  // namespace

motion::RawMotion read_motion(const std::string& path, const ReadOptions& options) {
  const MotionFormat format = checked_format(path, options);
  motion::RawMotion raw;
  switch (format) {
    case MotionFormat::dance_folder: {
      const fs::path p(path);
      std::error_code ec;
      raw = read_dance_folder(fs::is_directory(p, ec) ? path : p.parent_path().string(),
                              options.dance_clock);
      break;
    }
    case MotionFormat::c3d: raw = read_c3d(path); break;
    case MotionFormat::bvh: raw = read_bvh(path); break;
    case MotionFormat::amc:
      raw = read_amc(path, options.rate_hz > 0.0 ? options.rate_hz : kAmcDefaultRate_hz,
                     options.asf_path);
      raw.time_base.rule = options.rate_hz > 0.0 ? "given" : "assumed";
      if (options.rate_hz == 0.0) {
        raw.warnings.emplace_back("AMC stores no frame rate: assuming CMU's 120 Hz (give the rate "
                                  "if the take is otherwise, e.g. 60 Hz for CMU subjects 60 and 61)");
      }
      return raw;
    case MotionFormat::trc: raw = read_trc(path); break;
    case MotionFormat::csv: return read_csv(path, options.rate_hz);
    case MotionFormat::fbx:
    case MotionFormat::gltf:
    case MotionFormat::collada: return read_animation(path, AnimationOptions{options.take, options.rate_hz});
  }
  if (options.rate_hz > 0.0 && options.rate_hz != raw.rate_hz) {
    raw.warnings.push_back("frame rate " + keypose::detail::shortest(options.rate_hz) +
                           " Hz given, replacing the file's " + keypose::detail::shortest(raw.rate_hz) + " Hz");
    raw.facts.emplace_back("file_rate_hz", keypose::detail::shortest(raw.rate_hz));
    raw.rate_hz = options.rate_hz;
    raw.time_base.rule = "given";
    raw.time_base.nominal_rate_hz = options.rate_hz;
  }
  return raw;
}

BvhDocument read_as_bvh(const std::string& path, const ReadOptions& options) {
  const MotionFormat format = checked_format(path, options);
  if (format == MotionFormat::amc) {
    return amc_to_bvh(path, options.rate_hz > 0.0 ? options.rate_hz : kAmcDefaultRate_hz,
                      options.asf_path);
  }
  if (is_animation_format(format)) return animation_to_bvh(path, AnimationOptions{options.take, options.rate_hz});
  if (format != MotionFormat::bvh) {
    throw InputError(path + ": a " + std::string(to_string(format)) +
                     " motion holds points, not a skeleton hierarchy: BVH is written from a .bvh, "
                     "an .amc (with its .asf), an .fbx, .gltf, .glb or .dae");
  }
  BvhDocument doc = read_bvh_document(path);
  if (options.rate_hz > 0.0 && options.rate_hz != doc.rate_hz()) {
    doc.warnings.push_back("frame rate " + keypose::detail::shortest(options.rate_hz) +
                           " Hz given, replacing the file's " + keypose::detail::shortest(doc.rate_hz()) +
                           " Hz (Frame Time " + keypose::detail::shortest(1.0 / options.rate_hz) + " s)");
    doc.frame_time_s = 1.0 / options.rate_hz;
    doc.frame_time_text.clear();
  }
  return doc;
}

std::vector<std::string> write_motion(const std::string& path, const motion::RawMotion& motion) {
  const std::string ext = lower_extension(fs::path(path));
  if (ext == ".bvh") {
    throw InputError(path + ": cannot write points as BVH (" + std::to_string(motion.names.size()) +
                     " points of " + motion.source +
                     ", no skeleton hierarchy: write_bvh writes a BvhDocument, from a .bvh or an "
                     ".amc); writable: .trc, .c3d, .csv");
  }
  if (ext == ".trc") return write_trc(path, motion);
  if (ext == ".c3d") {
    write_c3d(path, motion);
    return {};
  }
  if (ext == ".csv") {
    write_csv(path, motion);
    return {};
  }
  throw InputError(path + ": cannot write motion as " +
                   (ext.empty() ? std::string("a file without extension") : "\"" + ext + "\"") +
                   "; writable: .trc, .c3d, .csv (and .bvh from a .bvh or .amc)");
}

std::string describe_json(const motion::RawMotion& m) {
  using nlohmann::ordered_json;
  const std::size_t points = m.names.size();
  const bool sized = m.positions.size() == m.frames * points * 3;

  // Gaps: per point, the frames where its sample is missing (any coordinate not finite).
  // Keys are unique (a repeated name gets " (2)", " (3)" …), found in hash sets and appended
  // in order: ordered_json's own lookups are linear, quadratic over thousands of points.
  ordered_json gaps = ordered_json::object();
  auto& gap_entries = gaps.get_ref<ordered_json::object_t&>();
  std::unordered_set<std::string> used;
  std::unordered_map<std::string, std::size_t> next_suffix;
  std::size_t missing_total = 0;
  for (std::size_t j = 0; j < points; ++j) {
    std::size_t missing = 0;
    for (std::size_t f = 0; sized && f < m.frames; ++f) {
      const double* p = m.positions.data() + (f * points + j) * 3;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) ++missing;
    }
    missing_total += missing;
    std::string key = m.names[j];
    if (used.contains(key)) {
      std::size_t& k = next_suffix.try_emplace(m.names[j], 2).first->second;
      do {
        key = m.names[j] + " (" + std::to_string(k++) + ")";
      } while (used.contains(key));
    }
    used.insert(key);
    // The vector under the ordered map: the key is known to be new.
    static_cast<std::vector<ordered_json::object_t::value_type>&>(gap_entries)
        .emplace_back(std::move(key), missing);
  }
  // A fact given twice keeps one key, its values joined by "; " (found through a hash map, as
  // the gaps above: a reader may give thousands).
  ordered_json facts = ordered_json::object();
  auto& fact_entries =
      static_cast<std::vector<ordered_json::object_t::value_type>&>(facts.get_ref<ordered_json::object_t&>());
  std::unordered_map<std::string, std::size_t> fact_at;
  for (const auto& [k, v] : m.facts) {
    const auto [it, added] = fact_at.try_emplace(k, fact_entries.size());
    if (added) {
      fact_entries.emplace_back(k, v);
    } else {
      auto& joined = fact_entries[it->second].second.get_ref<std::string&>();
      joined += "; ";
      joined += v;
    }
  }
  auto names_of = [&](const auto& indices) {
    ordered_json a = ordered_json::array();
    for (std::size_t i : indices) a.push_back(i < points ? m.names[i] : std::to_string(i));
    return a;
  };
  std::size_t reader_frozen = 0;
  for (auto f : m.reader_frozen) reader_frozen += f != 0 ? 1 : 0;
  // duration_s: the take's length, frames / rate, as summary.csv and result.json say it;
  // last_frame_s: the time of the last frame.
  const double duration = m.rate_hz > 0.0 ? static_cast<double>(m.frames) / m.rate_hz : 0.0;
  const double last_frame = m.frames > 0 && m.rate_hz > 0.0 ? static_cast<double>(m.frames - 1) / m.rate_hz : 0.0;

  ordered_json doc = {
      {"source", m.source},
      {"format", m.format},
      {"frames", m.frames},
      {"rate_hz", m.rate_hz},
      {"time_base",
       {{"rule", m.time_base.rule},
        {"nominal_rate_hz", m.time_base.nominal_rate_hz > 0.0 ? m.time_base.nominal_rate_hz : m.rate_hz},
        {"span_start_s", finite_or_null(m.time_base.span_start_s)},
        {"span_end_s", finite_or_null(m.time_base.span_end_s)}}},
      {"first_time_s", m.first_time_s},
      {"duration_s", duration},
      {"last_frame_s", last_frame},
      {"marker_count", points},
      {"markers", m.names},
      {"units", motion::to_string(m.unit)},
      {"units_stated", m.unit_stated},
      {"up_axis", motion::to_string(m.up_axis)},
      {"up_axis_stated", m.up_axis_stated},
      {"missing_samples", missing_total},
      {"gaps", gaps},
      {"bones", m.bones.size()},
      {"centre_points", names_of(m.centre_points)},
      {"heading_pair", m.heading_pair ? names_of(*m.heading_pair) : ordered_json(nullptr)},
      {"reader_frozen_frames", reader_frozen},
      {"audio_path", m.audio_path},
      {"audio_offset_s", m.audio_offset_s},
      {"facts", facts},
      {"warnings", m.warnings},
  };
  // Names from old files are not always UTF-8: replace what is not, rather than fail.
  return doc.dump(2, ' ', false, ordered_json::error_handler_t::replace) + "\n";
}

}  // namespace keypose::io
