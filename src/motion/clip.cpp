#include "keypose/motion/clip.hpp"

#include <cmath>
#include <cstring>
#include <sstream>
#include <utility>

#include "keypose/error.hpp"

namespace keypose::motion {

double metres_per(LengthUnit unit) noexcept {
  switch (unit) {
    case LengthUnit::metre: return 1.0;
    case LengthUnit::centimetre: return 0.01;
    case LengthUnit::millimetre: return 0.001;
  }
  return 1.0;
}

const char* to_string(LengthUnit unit) noexcept {
  switch (unit) {
    case LengthUnit::metre: return "m";
    case LengthUnit::centimetre: return "cm";
    case LengthUnit::millimetre: return "mm";
  }
  return "?";
}

const char* to_string(UpAxis axis) noexcept {
  switch (axis) {
    case UpAxis::x: return "x";
    case UpAxis::y: return "y";
    case UpAxis::z: return "z";
  }
  return "?";
}

void PrepareOptions::validate() const {
  if (frozen_min_frames == 1) {
    throw OptionError("frozen_min_frames: must be 0 (off) or at least 2, got 1");
  }
}

double Clip::duration_s() const noexcept {
  return frames_ == 0 ? 0.0 : static_cast<double>(frames_ - 1) / rate_hz_;
}

std::array<double, 3> Clip::centre(std::size_t f) const noexcept {
  std::array<double, 3> c{0.0, 0.0, 0.0};
  const double* p = positions_m_.data() + f * markers_ * 3;
  for (std::size_t m : centre_markers_) {
    for (std::size_t k = 0; k < 3; ++k) c[k] += p[m * 3 + k];
  }
  const double n = static_cast<double>(centre_markers_.size());
  for (double& v : c) v /= n;
  return c;
}

std::vector<std::uint8_t> find_frozen_runs(std::span<const double> records, std::size_t stride,
                                           std::size_t min_run) {
  const std::size_t n = stride == 0 ? 0 : records.size() / stride;
  std::vector<std::uint8_t> frozen(n, 0);
  if (min_run < 2 || n < 2) return frozen;
  std::size_t run_start = 0;
  auto close_run = [&](std::size_t end) {  // [run_start, end)
    if (end - run_start >= min_run) {
      for (std::size_t i = run_start; i < end; ++i) frozen[i] = 1;
    }
  };
  for (std::size_t i = 1; i < n; ++i) {
    // Bit-identical: compare the bytes, so that -0.0 vs 0.0 differ and NaN payloads count.
    const bool same = std::memcmp(records.data() + i * stride, records.data() + (i - 1) * stride,
                                  stride * sizeof(double)) == 0;
    if (!same) {
      close_run(i);
      run_start = i;
    }
  }
  close_run(n);
  return frozen;
}

namespace {

[[noreturn]] void fail(const RawMotion& raw, const std::string& what) {
  throw InputError(raw.source + ": " + what);
}

void check_index(const RawMotion& raw, std::size_t index, std::size_t points, const char* what) {
  if (index >= points) {
    std::ostringstream ss;
    ss << what << " refers to point " << index << ", but the motion has " << points << " points";
    fail(raw, ss.str());
  }
}

// Rotates file coordinates so that `up` becomes +y, keeping the frame right-handed.
//   z up: (x, y, z) → (x, z, −y)   (−90° about x)
//   x up: (x, y, z) → (−y, x, z)   (+90° about z)
void to_y_up(std::vector<double>& p, UpAxis up) {
  if (up == UpAxis::y) return;
  for (std::size_t i = 0; i + 2 < p.size(); i += 3) {
    const double x = p[i], y = p[i + 1], z = p[i + 2];
    if (up == UpAxis::z) {
      p[i] = x;
      p[i + 1] = z;
      p[i + 2] = -y;
    } else {
      p[i] = -y;
      p[i + 1] = x;
      p[i + 2] = z;
    }
  }
}

}  // namespace

Clip prepare(RawMotion raw, const PrepareOptions& options) {
  options.validate();
  const std::size_t points = raw.names.size();
  if (!(raw.rate_hz > 0.0) || !std::isfinite(raw.rate_hz)) {
    fail(raw, "frame rate must be a positive number, got " + std::to_string(raw.rate_hz));
  }
  if (raw.frames == 0) fail(raw, "the motion holds no frames");
  if (points == 0) fail(raw, "the motion holds no points");
  if (raw.positions.size() != raw.frames * points * 3) {
    std::ostringstream ss;
    ss << "holds " << raw.positions.size() << " coordinates, expected frames × points × 3 = "
       << raw.frames << " × " << points << " × 3";
    fail(raw, ss.str());
  }
  if (!raw.reader_frozen.empty() && raw.reader_frozen.size() != raw.frames) {
    fail(raw, "frozen-frame flags do not match the frame count");
  }
  for (const Bone& b : raw.bones) {
    check_index(raw, b.from.a, points, "a bone");
    check_index(raw, b.from.b, points, "a bone");
    check_index(raw, b.to.a, points, "a bone");
    check_index(raw, b.to.b, points, "a bone");
  }
  for (std::size_t c : raw.centre_points) check_index(raw, c, points, "the body centre");
  if (raw.heading_pair) {
    check_index(raw, (*raw.heading_pair)[0], points, "the heading pair");
    check_index(raw, (*raw.heading_pair)[1], points, "the heading pair");
  }
  if (!std::isfinite(raw.audio_offset_s)) fail(raw, "audio offset is not finite");

  Clip clip;
  clip.source_ = std::move(raw.source);
  clip.format_ = std::move(raw.format);
  clip.rate_hz_ = raw.rate_hz;
  clip.frames_ = raw.frames;
  clip.markers_ = points;
  clip.names_ = std::move(raw.names);
  clip.bones_ = std::move(raw.bones);
  clip.centre_markers_ = std::move(raw.centre_points);
  if (clip.centre_markers_.empty()) {
    // No body centre named: the centroid of all points.
    clip.centre_markers_.resize(points);
    for (std::size_t i = 0; i < points; ++i) clip.centre_markers_[i] = i;
    raw.warnings.emplace_back("no body centre given: using the centroid of all points");
  }
  clip.heading_pair_ = raw.heading_pair;
  clip.audio_offset_s_ = raw.audio_offset_s;
  clip.audio_path_ = std::move(raw.audio_path);
  clip.source_unit_ = raw.unit;
  clip.source_up_axis_ = raw.up_axis;

  // Frozen runs are judged on the data exactly as stored, before any arithmetic.
  const std::vector<std::uint8_t> frozen =
      find_frozen_runs(raw.positions, points * 3, options.frozen_min_frames);

  clip.positions_m_ = std::move(raw.positions);
  const double scale = metres_per(raw.unit);
  if (scale != 1.0) {
    for (double& v : clip.positions_m_) v *= scale;
  }
  to_y_up(clip.positions_m_, raw.up_axis);

  clip.status_.assign(clip.frames_, FrameStatus::valid);
  std::size_t frozen_count = 0, missing_count = 0;
  for (std::size_t f = 0; f < clip.frames_; ++f) {
    const bool reader_says = !raw.reader_frozen.empty() && raw.reader_frozen[f] != 0 &&
                             options.frozen_min_frames != 0;
    if (frozen[f] != 0 || reader_says) {
      clip.status_[f] = FrameStatus::frozen;
      ++frozen_count;
      continue;
    }
    const double* p = clip.positions_m_.data() + f * points * 3;
    for (std::size_t k = 0; k < points * 3; ++k) {
      if (!std::isfinite(p[k])) {
        clip.status_[f] = FrameStatus::missing;
        ++missing_count;
        break;
      }
    }
  }
  clip.valid_frames_ = clip.frames_ - frozen_count - missing_count;
  if (frozen_count > 0) {
    raw.warnings.push_back(std::to_string(frozen_count) +
                           " frames are part of frozen (bit-identical) runs and are not used");
  }
  if (missing_count > 0) {
    raw.warnings.push_back(std::to_string(missing_count) +
                           " frames have missing coordinates and are not used");
  }
  clip.warnings_ = std::move(raw.warnings);
  return clip;
}

}  // namespace keypose::motion
