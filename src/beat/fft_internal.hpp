// The one FFT the beat stage needs, the power spectrum of a real frame, behind a small interface
// so that the backend (KEYPOSE_FFT in CMake; FFTW today) stays out of every public header.
#pragma once

#include <cstddef>
#include <memory>
#include <span>

namespace keypose::beat::detail {

/// |X(f)|² of a real frame of fixed length n, for f = 0 … n/2. Implementations plan and allocate
/// in their constructor; compute() allocates nothing.
class PowerSpectrum {
 public:
  virtual ~PowerSpectrum() = default;
  virtual std::size_t size() const noexcept = 0;  ///< frame length n
  std::size_t bins() const noexcept { return size() / 2 + 1; }
  /// `frame` holds size() samples, `power` receives bins() values (unnormalised |X(f)|²).
  virtual void compute(std::span<const float> frame, std::span<float> power) = 0;
};

/// The backend chosen at build time, for frames of n samples (n ≥ 2, even).
std::unique_ptr<PowerSpectrum> make_power_spectrum(std::size_t n);



}  // namespace keypose::beat::detail
