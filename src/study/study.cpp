// STUDY.json: reading with full validation, writing.
#include <cctype>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "core/atomic_file_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/study/study.hpp"
#include "study/study_internal.hpp"

namespace keypose::study {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace detail {

bool is_track_id(std::string_view id) noexcept {
  if (id.empty() || id.size() > kMaxIdLength) return false;
  for (const char c : id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

bool is_inside_relative(const std::string& path) {
  if (path.empty()) return false;
  const fs::path p(path);
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory()) return false;
  for (const auto& part : p) {
    if (part == ".." || part == "." || part.empty()) return false;
  }
  return path.find('\\') == std::string::npos && path.back() != '/';
}

bool is_utc_timestamp(std::string_view t) noexcept {
  // YYYY-MM-DDTHH:MM:SSZ
  if (t.size() != 20) return false;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    switch (i) {
      case 4:
      case 7:
        if (c != '-') return false;
        break;
      case 10:
        if (c != 'T') return false;
        break;
      case 13:
      case 16:
        if (c != ':') return false;
        break;
      case 19:
        if (c != 'Z') return false;
        break;
      default:
        if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    }
  }
  return true;
}

std::string json_excerpt(const ordered_json& j) {
  std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

}  // namespace detail

std::string study_file(const Study& study, const std::string& relative) {
  const fs::path folder =
      study.path.empty() ? fs::current_path() : fs::path(study.path).parent_path();
  return (folder / relative).lexically_normal().string();
}

Study read_study(const std::string& path_string) {
  const fs::path path = fs::absolute(fs::path(path_string)).lexically_normal();
  const std::string file = path.string();
  const ordered_json doc = detail::parse_document(file, ::keypose::detail::read_file(path, ::keypose::detail::kSmallFileLimit));
  const detail::Checker c(file);
  if (!doc.is_object()) c.expected("", "a JSON object (STUDY.json)", doc);

  Study s;
  s.path = file;
  s.schema = c.string(doc, "", "schema");
  if (s.schema != kStudySchema) {
    c.fail("schema", "expected \"" + std::string(kStudySchema) + "\", found \"" + s.schema + "\"");
  }
  s.id = c.string(doc, "", "id");
  if (s.id.size() != 32 || s.id.find_first_not_of("0123456789abcdef") != std::string::npos) {
    c.fail("id", "expected 32 lower-case hex digits, found \"" + s.id + "\"");
  }
  s.created_utc = c.string(doc, "", "created_utc");
  if (!detail::is_utc_timestamp(s.created_utc)) {
    c.fail("created_utc",
           "expected a UTC time YYYY-MM-DDTHH:MM:SSZ, found \"" + s.created_utc + "\"");
  }
  s.question = c.string(doc, "", "question", true);
  s.instructions = c.string(doc, "", "instructions");

  const std::uint64_t trials = c.unsigned_integer(doc, "", "trials_per_participant");
  if (trials < 1 || trials > kMaxTrialsPerParticipant) {
    c.fail("trials_per_participant", "expected an integer in [1, " +
                                         std::to_string(kMaxTrialsPerParticipant) + "], found " +
                                         std::to_string(trials));
  }
  s.trials_per_participant = static_cast<std::size_t>(trials);

  const ordered_json& r = c.object(doc, "", "randomisation");
  s.randomisation.seed = c.unsigned_integer(r, "randomisation", "seed");
  s.randomisation.sides = c.string(r, "randomisation", "sides");
  if (s.randomisation.sides != "counterbalanced") {
    c.fail("randomisation.sides",
           "expected \"counterbalanced\", found \"" + s.randomisation.sides + "\"");
  }
  s.randomisation.order = c.string(r, "randomisation", "order");
  if (s.randomisation.order != "shuffled") {
    c.fail("randomisation.order", "expected \"shuffled\", found \"" + s.randomisation.order + "\"");
  }

  const ordered_json& conditions = c.member(doc, "", "conditions");
  if (!conditions.is_array() || conditions.size() != 2) {
    c.expected("conditions", "an array of two track ids", conditions);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string where = "conditions[" + std::to_string(i) + "]";
    if (!conditions[i].is_string()) c.expected(where, "a track id (string)", conditions[i]);
    s.conditions[i] = conditions[i].get<std::string>();
    if (!detail::is_track_id(s.conditions[i])) {
      c.fail(where,
             "expected a track id (letters, digits, '_', '-'), found \"" + s.conditions[i] + "\"");
    }
    if (s.conditions[i] == kOriginalTrack) c.fail(where, "the original cannot be a condition");
  }
  if (s.conditions[0] == s.conditions[1]) {
    c.fail("conditions", "expected two different tracks, found \"" + s.conditions[0] + "\" twice");
  }

  const ordered_json& dances = c.member(doc, "", "dances");
  if (!dances.is_array() || dances.empty()) c.expected("dances", "a non-empty array", dances);
  std::set<std::string> ids;
  const fs::path folder = path.parent_path();
  auto check_file = [&](const std::string& where, const std::string& relative) {
    if (!detail::is_inside_relative(relative)) {
      c.fail(where,
             "expected a path relative to the study's folder (no '..', not absolute), found \"" +
                 relative + "\"");
    }
    std::error_code ec;
    const fs::path full = folder / relative;
    if (!fs::is_regular_file(full, ec)) c.fail(where, "no such file: " + full.string());
  };
  for (std::size_t i = 0; i < dances.size(); ++i) {
    const std::string where = "dances[" + std::to_string(i) + "]";
    const ordered_json& d = dances[i];
    if (!d.is_object()) c.expected(where, "an object", d);
    Dance dance;
    dance.id = c.string(d, where, "id");
    if (!detail::is_track_id(dance.id)) {
      c.fail(where + ".id",
             "expected an id (letters, digits, '_', '-'), found \"" + dance.id + "\"");
    }
    if (!ids.insert(dance.id).second)
      c.fail(where + ".id", "\"" + dance.id + "\" is the id of an earlier dance");
    dance.name = c.string(d, where, "name");
    dance.analysis = c.string(d, where, "analysis");
    dance.player = c.string(d, where, "player");
    check_file(where + ".player", dance.player);
    const ordered_json& song = c.member(d, where, "song");
    if (!song.is_null()) {
      if (!song.is_string()) c.expected(where + ".song", "a file name (string) or null", song);
      dance.song = song.get<std::string>();
      check_file(where + ".song", *dance.song);
    }
    s.dances.push_back(std::move(dance));
  }
  return s;
}

std::string study_json(const Study& s) {
  ordered_json dances = ordered_json::array();
  for (const Dance& d : s.dances) {
    dances.push_back({{"id", d.id},
                      {"name", d.name},
                      {"analysis", d.analysis},
                      {"player", d.player},
                      {"song", d.song ? ordered_json(*d.song) : ordered_json(nullptr)}});
  }
  const ordered_json doc = {
      {"schema", s.schema},
      {"id", s.id},
      {"created_utc", s.created_utc},
      {"question", s.question},
      {"instructions", s.instructions},
      {"trials_per_participant", s.trials_per_participant},
      {"randomisation",
       {{"seed", s.randomisation.seed},
        {"sides", s.randomisation.sides},
        {"order", s.randomisation.order}}},
      {"conditions", {s.conditions[0], s.conditions[1]}},
      {"dances", dances},
  };
  return doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace keypose::study
