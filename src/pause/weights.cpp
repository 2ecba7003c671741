#include "keypose/pause/weights.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "core/atomic_file_internal.hpp"
#include "core/text_internal.hpp"
#include "keypose/error.hpp"
#include "motion/body_names_internal.hpp"

namespace keypose::pause {

namespace {
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}
}  // namespace

std::vector<double> read_weights(const std::string& path, const std::vector<std::string>& names,
                                 double default_weight) {
  const std::string text = detail::without_bom(detail::read_file(path, detail::kSmallFileLimit));
  std::unordered_map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < names.size(); ++i) index.emplace(names[i], i);
  std::vector<double> w(names.size(), default_weight);
  std::vector<bool> seen(names.size(), false);
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  auto fail = [&](const std::string& what) {
    throw InputError(path + ": line " + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    line = trim(line);
    if (line.empty()) continue;
    const auto sep = line.find_first_of(", \t");
    if (sep == std::string::npos) fail("expected \"name,weight\", found \"" + line + "\"");
    const std::string name = trim(line.substr(0, sep));
    std::string v = trim(line.substr(sep + 1));
    if (!v.empty() && v.front() == ',') v = trim(v.substr(1));  // "name , weight"
    double x = 0.0;
    const auto res = std::from_chars(v.data(), v.data() + v.size(), x);
    if (res.ec != std::errc() || res.ptr != v.data() + v.size()) {
      fail("expected a number after \"" + name + "\", found \"" + v + "\"");
    }
    if (!std::isfinite(x) || x < 0.0) fail("weight of \"" + name + "\" must be ≥ 0, found " + v);
    const auto it = index.find(name);
    if (it == index.end()) fail("\"" + name + "\" is not a marker of this motion");
    if (seen[it->second]) fail("\"" + name + "\" is listed twice");
    seen[it->second] = true;
    w[it->second] = x;
  }
  return w;
}

const std::vector<std::string>& weight_presets() {
  static const std::vector<std::string> presets = {"uniform", "extremities"};
  return presets;
}

std::vector<double> preset_weights(const std::string& preset, const std::vector<std::string>& names) {
  // Extremities count twice: they carry most of a dance's expression and stop at its poses,
  // while the trunk keeps drifting.
  constexpr double kExtremityWeight = 2.0;
  if (preset == "uniform") return std::vector<double>(names.size(), 1.0);
  if (preset == "extremities") {
    std::vector<double> w(names.size(), 1.0);
    bool found = false;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (motion::detail::body_part(names[i]) != motion::detail::BodyPart::other) {
        w[i] = kExtremityWeight;
        found = true;
      }
    }
    if (!found) {
      throw InputError("weights preset \"extremities\": no point is named as a hand, foot or head "
                       "(e.g. LFHD, Head, LWRA, LeftHand, LANK, LeftFoot, RTOE)");
    }
    return w;
  }
  std::string list;
  for (const auto& p : weight_presets()) list += (list.empty() ? "" : ", ") + p;
  throw OptionError("weights preset: expected one of " + list + ", got \"" + preset + "\"");
}

}  // namespace keypose::pause
