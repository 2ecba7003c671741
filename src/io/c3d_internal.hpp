// Private pieces of the C3D reader, exposed for its tests: the three processor formats' scalars.
#pragma once

#include <bit>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace keypose::io::c3d_detail {

/// The processor byte of the parameter section header (byte 4 of the parameter block).
enum class Processor : std::uint8_t { intel = 84, dec = 85, mips = 86 };

/// "Intel", "DEC" or "MIPS".
const char* to_string(Processor processor) noexcept;

/// A DEC VAX F-floating number as a DEC C3D file stores it, converted exactly to a double.
///
/// The four bytes are two little-endian 16-bit words, the first holding the sign (bit 15), the
/// 8-bit exponent (bits 14–7, excess 128) and the top 7 fraction bits, the second the low 16
/// fraction bits. The value is 0.1f × 2^(e − 128) with a hidden leading 1 after the binary point:
/// (0.5 + f / 2^24) × 2^(e − 128). Every VAX F value is a double exactly (the range is 2^±127 and
/// the precision 24 bits), so no rounding happens. Exponent 0 with sign 0 is zero (whatever the
/// fraction: a "dirty zero"); exponent 0 with sign 1 is the reserved operand, returned as NaN.
double vax_f_to_double(const unsigned char* bytes) noexcept;

/// Read-only view of a file's bytes that decodes 16-bit words and 32-bit reals in one processor
/// format. Bounds are the caller's duty (checked with has()); an access out of bounds is a
/// programmer error and asserts.
class Bytes {
 public:
  Bytes(std::string_view data, Processor processor) noexcept : data_(data), processor_(processor) {}

  std::size_t size() const noexcept { return data_.size(); }
  Processor processor() const noexcept { return processor_; }
  /// True when bytes [offset, offset + n) lie inside the file (no overflow for huge values).
  bool has(std::uint64_t offset, std::uint64_t n) const noexcept {
    return offset <= data_.size() && n <= data_.size() - offset;
  }

  std::uint8_t u8(std::size_t offset) const noexcept {
    assert(has(offset, 1));
    return static_cast<std::uint8_t>(data_[offset]);
  }
  /// A signed byte (two's complement), as an int.
  int i8(std::size_t offset) const noexcept {
    const int v = u8(offset);
    return v > 127 ? v - 256 : v;
  }
  /// A 16-bit word: little-endian for Intel and DEC, big-endian for MIPS.
  std::uint16_t u16(std::size_t offset) const noexcept {
    assert(has(offset, 2));
    const unsigned b0 = u8(offset);
    const unsigned b1 = u8(offset + 1);
    return static_cast<std::uint16_t>(processor_ == Processor::mips ? (b0 << 8) | b1
                                                                    : (b1 << 8) | b0);
  }
  std::int16_t i16(std::size_t offset) const noexcept {
    return std::bit_cast<std::int16_t>(u16(offset));
  }
  /// A 32-bit real: IEEE-754 little-endian (Intel), IEEE-754 big-endian (MIPS) or VAX F (DEC).
  double real(std::size_t offset) const noexcept {
    assert(has(offset, 4));
    const auto* p = reinterpret_cast<const unsigned char*>(data_.data() + offset);
    if (processor_ == Processor::dec) return vax_f_to_double(p);
    const std::uint32_t bits = processor_ == Processor::mips
                                   ? (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) |
                                         (std::uint32_t{p[2]} << 8) | p[3]
                                   : (std::uint32_t{p[3]} << 24) | (std::uint32_t{p[2]} << 16) |
                                         (std::uint32_t{p[1]} << 8) | p[0];
    return static_cast<double>(std::bit_cast<float>(bits));
  }
  std::string_view text(std::size_t offset, std::size_t n) const noexcept {
    assert(has(offset, n));
    return data_.substr(offset, n);
  }

 private:
  std::string_view data_;
  Processor processor_;
};

}  // namespace keypose::io::c3d_detail
