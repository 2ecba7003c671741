#include "motion/body_names_internal.hpp"

#include <cctype>
#include <initializer_list>
#include <utility>

namespace keypose::motion::detail {

namespace {

std::string_view strip_prefix(std::string_view name) {
  const auto cut = name.find_last_of(":|");
  return cut == std::string_view::npos ? name : name.substr(cut + 1);
}

bool is_upper(char c) { return std::isupper(static_cast<unsigned char>(c)) != 0; }
bool is_lower(char c) { return std::islower(static_cast<unsigned char>(c)) != 0; }
bool is_alnum(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; }
char lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

}  // namespace

std::string normalize_name(std::string_view name) {
  std::string out;
  for (char c : strip_prefix(name)) {
    if (c == '.' || c == '_' || c == '-' || c == ' ' || c == '\t') continue;
    out.push_back(lower(c));
  }
  return out;
}

std::vector<std::string> name_words(std::string_view name) {
  const std::string_view s = strip_prefix(name);
  std::vector<std::string> words;
  std::string word;
  auto flush = [&] {
    if (!word.empty()) words.push_back(std::move(word));
    word.clear();
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (!is_alnum(c)) {
      flush();
      continue;
    }
    if (!word.empty() && is_upper(c)) {
      const char prev = s[i - 1];
      const bool next_lower = i + 1 < s.size() && is_lower(s[i + 1]);
      // "aB" starts a word at B; "ABc" starts one at B (an acronym followed by a word).
      if (is_lower(prev) || (is_upper(prev) && next_lower)) flush();
    }
    word.push_back(lower(c));
  }
  flush();
  return words;
}

std::optional<std::size_t> find_normalized(const std::vector<std::string>& normals,
                                           std::string_view normal) {
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (normals[i] == normal) return i;
  }
  return std::nullopt;
}

namespace {

std::vector<std::string> normals_of(const std::vector<std::string>& names) {
  std::vector<std::string> n;
  n.reserve(names.size());
  for (const auto& name : names) n.push_back(normalize_name(name));
  return n;
}

// The first of `candidates` present among the points.
std::optional<std::size_t> first_of(const std::vector<std::string>& normals,
                                    std::initializer_list<std::string_view> candidates) {
  for (std::string_view c : candidates) {
    if (auto i = find_normalized(normals, c)) return i;
  }
  return std::nullopt;
}

struct Pair {
  std::string_view left;
  std::string_view right;
};

// Front and back pelvis markers: Plug-in Gait; OpenSim, Qualisys, BTS (L.ASIS, L_ASIS, l asis);
// Xsens (pLeftASI).
constexpr std::pair<Pair, Pair> kPelvisMarkers[] = {
    {{"lasi", "rasi"}, {"lpsi", "rpsi"}},
    {{"lasis", "rasis"}, {"lpsis", "rpsis"}},
    {{"pleftasi", "prightasi"}, {"pleftpsi", "prightpsi"}},
};

// Hip pairs, most specific first: pelvis markers, then skeleton hip joints.
constexpr Pair kHipPairs[] = {
    {"lasi", "rasi"},         {"lasis", "rasis"},       {"pleftasi", "prightasi"},
    {"lfwt", "rfwt"},
    {"leftupleg", "rightupleg"}, {"lhipjoint", "rhipjoint"}, {"lhjc", "rhjc"},
    {"lhip", "rhip"},         {"lefthip", "righthip"},  {"leftupperleg", "rightupperleg"},
    {"leftwaist", "rightwaist"},
};

std::optional<std::array<std::size_t, 2>> find_pair(const std::vector<std::string>& normals,
                                                    const Pair& p) {
  const auto l = find_normalized(normals, p.left);
  const auto r = find_normalized(normals, p.right);
  if (l && r && *l != *r) return std::array<std::size_t, 2>{*l, *r};
  return std::nullopt;
}

}  // namespace

std::vector<std::size_t> centre_by_names(const std::vector<std::string>& names) {
  const std::vector<std::string> n = normals_of(names);
  // Pelvis markers (Plug-in Gait, OpenSim/Qualisys/BTS, Xsens): both ASIS, with both PSIS or
  // else the sacrum.
  for (const auto& [asis, psis] : kPelvisMarkers) {
    if (auto front = find_pair(n, asis)) {
      std::vector<std::size_t> c = {(*front)[0], (*front)[1]};
      if (auto back = find_pair(n, psis)) {
        c.insert(c.end(), back->begin(), back->end());
      } else if (auto sacrum = first_of(n, {"sacr", "sacrum", "vsacral", "psacrum"})) {
        c.push_back(*sacrum);
      }
      return c;
    }
  }
  // CMU / older Vicon waist markers.
  if (auto front = find_pair(n, {"lfwt", "rfwt"})) {
    std::vector<std::size_t> c = {(*front)[0], (*front)[1]};
    if (auto back = find_pair(n, {"lbwt", "rbwt"})) c.insert(c.end(), back->begin(), back->end());
    return c;
  }
  // One pelvis joint of a skeleton. "root" last: some skeletons keep a root that never moves
  // and carry the trajectory on Hips.
  for (std::string_view joint : {"hips", "pelvis", "pelv", "midhip", "waist", "hip", "root"}) {
    if (auto i = find_normalized(n, joint)) return {*i};
  }
  // A pair of hip joints.
  for (const Pair& p : kHipPairs) {
    if (auto pair = find_pair(n, p)) return {(*pair)[0], (*pair)[1]};
  }
  return {};
}

std::optional<std::array<std::size_t, 2>> heading_by_names(const std::vector<std::string>& names) {
  const std::vector<std::string> n = normals_of(names);
  for (const Pair& p : kHipPairs) {
    if (auto pair = find_pair(n, p)) return pair;
  }
  return std::nullopt;
}

namespace {

struct PartWord {
  std::string_view word;
  BodyPart part;
  bool side_may_be_glued;  // "LFHD", "RANK", "lhand": the side letter written into the word
};

// Words of extremity names in common marker sets and skeletons. "ear"/"eye" only as whole
// words: glued sides would read "rear" (OpenSim's R.Thigh.Rear) as an ear.
constexpr PartWord kPartWords[] = {
    {"head", BodyPart::head, true},      {"headtop", BodyPart::head, true},
    {"forehead", BodyPart::head, true},  {"fhd", BodyPart::head, true},
    {"bhd", BodyPart::head, true},       {"nose", BodyPart::head, false},
    {"skull", BodyPart::head, false},    {"ear", BodyPart::head, false},
    {"eye", BodyPart::head, false},      {"crown", BodyPart::head, false},
    {"hand", BodyPart::hand, true},      {"wrist", BodyPart::hand, true},
    {"wra", BodyPart::hand, true},       {"wrb", BodyPart::hand, true},
    {"fin", BodyPart::hand, true},       {"finger", BodyPart::hand, true},
    {"fingers", BodyPart::hand, true},   {"thumb", BodyPart::hand, true},
    {"palm", BodyPart::hand, true},      {"foot", BodyPart::foot, true},
    {"feet", BodyPart::foot, false},     {"toe", BodyPart::foot, true},
    {"toes", BodyPart::foot, true},      {"heel", BodyPart::foot, true},
    {"hee", BodyPart::foot, true},       {"ank", BodyPart::foot, true},
    {"ankle", BodyPart::foot, true},     {"midfoot", BodyPart::foot, true},
    {"toebase", BodyPart::foot, true},
};

BodyPart part_of_word(std::string_view w, bool glued_only) {
  for (const PartWord& p : kPartWords) {
    if (p.word == w && (!glued_only || p.side_may_be_glued)) return p.part;
  }
  return BodyPart::other;
}

}  // namespace

BodyPart body_part(std::string_view name) {
  for (const std::string& w : name_words(name)) {
    if (BodyPart p = part_of_word(w, false); p != BodyPart::other) return p;
    for (std::string_view side : {"left", "right", "l", "r"}) {
      if (w.size() > side.size() && w.starts_with(side)) {
        if (BodyPart p = part_of_word(std::string_view(w).substr(side.size()), true);
            p != BodyPart::other) {
          return p;
        }
      }
    }
  }
  return BodyPart::other;
}

}  // namespace keypose::motion::detail
