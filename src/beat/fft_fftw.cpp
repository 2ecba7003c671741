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

class FftwAutocorrelation final : public Autocorrelation {
 public:
  FftwAutocorrelation(std::size_t max_length, std::size_t max_lag) {
    n_ = 2;
    while (n_ < max_length + max_lag + 1) n_ *= 2;  // no circular wrap up to max_lag
    const std::lock_guard<std::mutex> lock(planner_mutex());
    real_ = fftwf_alloc_real(n_);
    spectrum_ = fftwf_alloc_complex(n_ / 2 + 1);
    if (real_ != nullptr && spectrum_ != nullptr) {
      forward_ = fftwf_plan_dft_r2c_1d(static_cast<int>(n_), real_, spectrum_, FFTW_ESTIMATE);
      inverse_ = fftwf_plan_dft_c2r_1d(static_cast<int>(n_), spectrum_, real_, FFTW_ESTIMATE);
    }
    if (forward_ == nullptr || inverse_ == nullptr) {
      release();
      throw std::bad_alloc();
    }
  }
  ~FftwAutocorrelation() override {
    const std::lock_guard<std::mutex> lock(planner_mutex());
    release();
  }
  FftwAutocorrelation(const FftwAutocorrelation&) = delete;
  FftwAutocorrelation& operator=(const FftwAutocorrelation&) = delete;

  void compute(std::span<const double> x, std::size_t max_lag, std::span<double> out) override {
    assert(x.size() + max_lag + 1 <= n_ && out.size() == max_lag + 1);
    for (std::size_t i = 0; i < n_; ++i) real_[i] = i < x.size() ? static_cast<float>(x[i]) : 0.0f;
    fftwf_execute(forward_);
    for (std::size_t k = 0; k < n_ / 2 + 1; ++k) {
      spectrum_[k][0] = spectrum_[k][0] * spectrum_[k][0] + spectrum_[k][1] * spectrum_[k][1];
      spectrum_[k][1] = 0.0f;
    }
    fftwf_execute(inverse_);
    const double scale = 1.0 / static_cast<double>(n_);  // FFTW's inverse is unnormalised
    for (std::size_t l = 0; l <= max_lag; ++l) {
      out[l] = l < x.size() ? static_cast<double>(real_[l]) * scale : 0.0;
    }
  }

 private:
  void release() noexcept {
    if (forward_ != nullptr) fftwf_destroy_plan(forward_);
    if (inverse_ != nullptr) fftwf_destroy_plan(inverse_);
    if (real_ != nullptr) fftwf_free(real_);
    if (spectrum_ != nullptr) fftwf_free(spectrum_);
    forward_ = inverse_ = nullptr;
    real_ = nullptr;
    spectrum_ = nullptr;
  }

  std::size_t n_ = 0;
  float* real_ = nullptr;
  fftwf_complex* spectrum_ = nullptr;
  fftwf_plan forward_ = nullptr;
  fftwf_plan inverse_ = nullptr;
};

}  // namespace

std::unique_ptr<PowerSpectrum> make_power_spectrum(std::size_t n) {
  return std::make_unique<FftwPowerSpectrum>(n);
}

std::unique_ptr<Autocorrelation> make_autocorrelation(std::size_t max_length, std::size_t max_lag) {
  return std::make_unique<FftwAutocorrelation>(max_length, max_lag);
}

}  // namespace keypose::beat::detail
