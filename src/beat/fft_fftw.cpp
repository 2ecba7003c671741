// FFTW backend of the power spectrum (single precision, fftwf_*).
#include <fftw3.h>

#include <cassert>
#include <mutex>
#include <new>
#include <stdexcept>

#include "beat/fft_internal.hpp"

namespace keypose::beat::detail {

namespace {

// FFTW's planner is not thread-safe; fftwf_execute on distinct plans is.
std::mutex& planner_mutex() {
  static std::mutex mutex;
  return mutex;
}

class FftwPowerSpectrum final : public PowerSpectrum {
 public:
  explicit FftwPowerSpectrum(std::size_t n) : n_(n) {
    assert(n >= 2 && n % 2 == 0);
    const std::lock_guard<std::mutex> lock(planner_mutex());
    in_ = fftwf_alloc_real(n);
    out_ = fftwf_alloc_complex(n / 2 + 1);
    if (in_ != nullptr && out_ != nullptr) {
      // FFTW_ESTIMATE: no measuring, the arrays are not touched while planning.
      plan_ = fftwf_plan_dft_r2c_1d(static_cast<int>(n), in_, out_, FFTW_ESTIMATE);
    }
    if (plan_ == nullptr) {
      release();
      throw std::bad_alloc();
    }
  }
  ~FftwPowerSpectrum() override {
    const std::lock_guard<std::mutex> lock(planner_mutex());
    release();
  }
  FftwPowerSpectrum(const FftwPowerSpectrum&) = delete;
  FftwPowerSpectrum& operator=(const FftwPowerSpectrum&) = delete;

  std::size_t size() const noexcept override { return n_; }

  void compute(std::span<const float> frame, std::span<float> power) override {
    assert(frame.size() == n_ && power.size() == n_ / 2 + 1);
    for (std::size_t i = 0; i < n_; ++i) in_[i] = frame[i];
    fftwf_execute(plan_);
    for (std::size_t k = 0; k < power.size(); ++k) {
      power[k] = out_[k][0] * out_[k][0] + out_[k][1] * out_[k][1];
    }
  }

 private:
  void release() noexcept {
    if (plan_ != nullptr) fftwf_destroy_plan(plan_);
    if (in_ != nullptr) fftwf_free(in_);
    if (out_ != nullptr) fftwf_free(out_);
    plan_ = nullptr;
    in_ = nullptr;
    out_ = nullptr;
  }

  std::size_t n_;
  float* in_ = nullptr;
  fftwf_complex* out_ = nullptr;
  fftwf_plan plan_ = nullptr;
};

}  // namespace

std::unique_ptr<PowerSpectrum> make_power_spectrum(std::size_t n) {
  return std::make_unique<FftwPowerSpectrum>(n);
}

}  // namespace keypose::beat::detail
