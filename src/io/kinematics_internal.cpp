#include "io/kinematics_internal.hpp"

#include <charconv>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <system_error>

#include "keypose/error.hpp"

namespace keypose::io::detail {

bool LineSplitter::next(Line& line) noexcept {
  if (pos_ >= text_.size()) return false;
  const std::size_t start = pos_;
  std::size_t end = start;
  while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') ++end;
  line.text = text_.substr(start, end - start);
  if (end < text_.size()) {
    // CRLF is one break; a lone CR or LF is one break.
    pos_ = (text_[end] == '\r' && end + 1 < text_.size() && text_[end + 1] == '\n') ? end + 2 : end + 1;
  } else {
    pos_ = end;
  }
  line.number = ++number_;
  return true;
}

void split_tokens(std::string_view line, std::vector<std::string_view>& out,
                  std::string_view separators) {
  out.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    i = line.find_first_not_of(separators, i);
    if (i == std::string_view::npos) break;
    std::size_t j = line.find_first_of(separators, i);
    if (j == std::string_view::npos) j = line.size();
    out.push_back(line.substr(i, j - i));
    i = j;
  }
}

bool parse_number(std::string_view token, double& out) noexcept {
  if (token.empty()) return false;
  if (token.front() == '+') {
    token.remove_prefix(1);
    // "+-1" and "+" alone are not numbers.
    if (token.empty() || token.front() == '-' || token.front() == '+') return false;
  }
  // from_chars also accepts "inf" and "nan": they start with a letter, no number here does.
  const char c = token.front() == '-' && token.size() > 1 ? token[1] : token.front();
  if (!((c >= '0' && c <= '9') || c == '.')) return false;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ptr != token.data() + token.size()) return false;
  if (ec == std::errc::result_out_of_range) {
    // Underflow (e.g. 1e-400) is a number near zero; overflow is not a finite number.
    const std::string copy(token);
    const double w = std::strtod(copy.c_str(), nullptr);
    if (!std::isfinite(w) || std::abs(w) > 1.0) return false;
    v = w;
  } else if (ec != std::errc()) {
    return false;
  }
  if (!std::isfinite(v)) return false;
  out = v;
  return true;
}

bool parse_count(std::string_view token, std::size_t& out, std::size_t max) noexcept {
  if (token.empty() || token.size() > 30) return false;
  std::size_t v = 0;
  for (const char c : token) {
    if (c < '0' || c > '9') return false;
    const auto d = static_cast<std::size_t>(c - '0');
    if (d > max || v > (max - d) / 10) return false;  // v * 10 + d would exceed max
    v = v * 10 + d;
  }
  out = v;
  return true;
}

std::string shown(std::string_view token) {
  constexpr std::size_t kMaxShown = 40;
  std::string s = "'";
  const std::size_t n = std::min(token.size(), kMaxShown);
  for (std::size_t i = 0; i < n; ++i) {
    const auto u = static_cast<unsigned char>(token[i]);
    if (u >= 0x20 && u < 0x7f) {
      s += static_cast<char>(u);
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      s += "\\x";
      s += kHex[u >> 4];
      s += kHex[u & 0xf];
    }
  }
  if (token.size() > kMaxShown) s += "…";
  s += "'";
  return s;
}

void fail_at_line(const std::string& file, std::size_t line, const std::string& what) {
  throw InputError(file + ": line " + std::to_string(line) + ": " + what);
}

Eigen::Matrix3d axis_rotation(int axis, double radians) {
  const double c = std::cos(radians);
  const double s = std::sin(radians);
  Eigen::Matrix3d r;
  switch (axis) {
    case 0:
      r << 1, 0, 0,  //
          0, c, -s,  //
          0, s, c;
      break;
    case 1:
      r << c, 0, s,  //
          0, 1, 0,   //
          -s, 0, c;
      break;
    default:
      r << c, -s, 0,  //
          s, c, 0,    //
          0, 0, 1;
      break;
  }
  return r;
}

std::string normalized_joint_name(std::string_view name) {
  const std::size_t colon = name.rfind(':');
  if (colon != std::string_view::npos) name.remove_prefix(colon + 1);
  std::string s;
  for (const char c : name) {
    if (c == '_' || c == '-' || c == '.' || c == ' ') continue;
    s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return s;
}

Landmarks skeleton_landmarks(const std::vector<std::string>& names, const std::vector<std::uint8_t>& end_site,
                             const std::vector<double>& positions, std::size_t frames) {
  const std::size_t points = names.size();
  Landmarks out;
  if (points == 0) return out;
  auto find = [&](std::string_view key) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < points; ++i) {
      if (end_site[i] == 0 && normalized_joint_name(names[i]) == key) return i;
    }
    return std::nullopt;
  };
  auto moves = [&](std::size_t i) {
    for (std::size_t f = 1; f < frames; ++f) {
      for (std::size_t k = 0; k < 3; ++k) {
        if (positions[(f * points + i) * 3 + k] != positions[i * 3 + k]) return true;
      }
    }
    return false;
  };
  if (!moves(0)) {
    std::optional<std::size_t> hips;
    for (const char* key : {"hips", "hip", "pelvis"}) {
      hips = find(key);
      if (hips) break;
    }
    for (std::size_t i = 1; i < points && !hips; ++i) {
      if (end_site[i] == 0 && moves(i)) hips = i;
    }
    if (hips) out.centre = *hips;
  }
  static constexpr std::array<std::array<const char*, 2>, 11> kHipPairs = {{
      {"leftupleg", "rightupleg"},
      {"lefthip", "righthip"},
      {"lhip", "rhip"},
      {"hipl", "hipr"},
      {"upperlegl", "upperlegr"},
      {"leftupperleg", "rightupperleg"},
      {"lupleg", "rupleg"},
      {"leftthigh", "rightthigh"},
      {"lthigh", "rthigh"},
      {"thighl", "thighr"},
      {"lfemur", "rfemur"},
  }};
  for (const auto& pair : kHipPairs) {
    const auto l = find(pair[0]);
    const auto r = find(pair[1]);
    if (l && r) {
      out.heading_pair = std::array<std::size_t, 2>{*l, *r};
      break;
    }
  }
  return out;
}

}  // namespace keypose::io::detail
