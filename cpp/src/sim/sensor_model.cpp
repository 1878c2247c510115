#include "screwsim/sim/sensor_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "screwsim/control/check.hpp"

namespace screwsim {

namespace {

// Longest latency accepted: bounds the ring buffer whatever the input.
constexpr double kMaxLatency = 1.0;  // s

// Stream ids: one per random component, so switching one on never shifts another's draws.
enum Stream : std::uint64_t { kNoise = 1, kDrift = 2, kDropout = 3, kEncoder = 4 };

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

inline std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

template <typename Derived>
bool any_nonzero(const Eigen::MatrixBase<Derived>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (v[i] != 0.0) return true;
  return false;
}

}  // namespace

// ---- random stream ------------------------------------------------------------------------

void RandomStream::seed(std::uint64_t seed, std::uint64_t stream) {
  // SplitMix64 over (seed, stream): distinct, well-mixed, never all-zero states
  std::uint64_t x = seed ^ (stream * 0xD1B54A32D192ED03ull);
  for (auto& s : s_) s = splitmix64(x);
  has_cached_ = false;
  cached_ = 0.0;
}

std::uint64_t RandomStream::next() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double RandomStream::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

double RandomStream::normal() {
  if (has_cached_) {
    has_cached_ = false;
    return cached_;
  }
  const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * M_PI * u2;
  cached_ = r * std::sin(a);
  has_cached_ = true;
  return r * std::cos(a);
}

// ---- parameters ---------------------------------------------------------------------------

void SensorParams::validate(double sample_period) const {
  check::positive("sample_period", sample_period);
  for (int i = 0; i < 6; ++i) {
    const std::string k = "[" + std::to_string(i) + "]";
    check::non_negative("noise_std" + k, noise_std[i]);
    check::finite("bias" + k, bias[i]);
    check::non_negative("drift_density" + k, drift_density[i]);
    check::non_negative("resolution" + k, resolution[i]);
  }
  if (std::isnan(drift_time_constant) || !(drift_time_constant > 0.0))
    throw std::invalid_argument("drift_time_constant must be > 0 (inf: a random walk), got " +
                                check::fmt(drift_time_constant));
  check::non_negative("cutoff_hz", cutoff_hz);
  check::non_negative("latency", latency);
  if (latency > kMaxLatency)
    throw std::invalid_argument("latency must be <= " + check::fmt(kMaxLatency) + " s, got " +
                                check::fmt(latency));
  const double ticks = latency / sample_period;
  if (std::abs(ticks - std::round(ticks)) > 1e-6 * std::max(1.0, ticks))
    throw std::invalid_argument("latency (" + check::fmt(latency) + " s) must be a whole number of samples of " +
                                check::fmt(sample_period) + " s");
  if (!std::isfinite(dropout) || dropout < 0.0 || dropout >= 1.0)
    throw std::invalid_argument("dropout must be a probability in [0, 1), got " + check::fmt(dropout));
  for (int i = 0; i < kArmDof; ++i) {
    const std::string k = "[" + std::to_string(i) + "]";
    check::non_negative("q_noise_std" + k, q_noise_std[i]);
    check::non_negative("qd_noise_std" + k, qd_noise_std[i]);
  }
}

bool SensorParams::ft_active() const {
  return any_nonzero(noise_std) || any_nonzero(bias) || any_nonzero(drift_density) ||
         any_nonzero(resolution) || cutoff_hz > 0.0 || latency > 0.0 || dropout > 0.0;
}

bool SensorParams::encoder_active() const { return any_nonzero(q_noise_std) || any_nonzero(qd_noise_std); }

// ---- the model ----------------------------------------------------------------------------

void SensorModel::configure(const SensorParams& params, double sample_period, std::uint64_t seed) {
  params.validate(sample_period);
  params_ = params;
  dt_ = sample_period;
  seed_ = seed;
  ft_active_ = params.ft_active();
  encoder_active_ = params.encoder_active();
  filter_on_ = params.cutoff_hz > 0.0;
  noise_on_ = any_nonzero(params.noise_std);
  bias_on_ = any_nonzero(params.bias);
  drift_on_ = any_nonzero(params.drift_density);
  quant_on_ = any_nonzero(params.resolution);
  alpha_ = filter_on_ ? 1.0 - std::exp(-2.0 * M_PI * params.cutoff_hz * dt_) : 1.0;
  const double tau = params.drift_time_constant;
  if (std::isinf(tau)) {
    drift_a_ = 1.0;
    drift_gain_ = params.drift_density * std::sqrt(dt_);
  } else {
    drift_a_ = std::exp(-dt_ / tau);
    // -expm1(-2 dt / tau) = 1 - a^2 without cancellation for tau >> dt
    drift_gain_ = params.drift_density * std::sqrt(0.5 * tau * -std::expm1(-2.0 * dt_ / tau));
  }
  latency_ticks_ = static_cast<int>(std::lround(params.latency / dt_));
  ring_.assign(static_cast<size_t>(6 * (latency_ticks_ + 1)), 0.0);
  restart();
}

void SensorModel::restart() {
  noise_rng_.seed(seed_, kNoise);
  drift_rng_.seed(seed_, kDrift);
  dropout_rng_.seed(seed_, kDropout);
  encoder_rng_.seed(seed_, kEncoder);
  filter_y_.setZero();
  drift_.setZero();
  out_.setZero();
  std::fill(ring_.begin(), ring_.end(), 0.0);
  samples_ = 0;
  last_dropped_ = false;
  dq_.setZero();
  dqd_.setZero();
}

const Vector6& SensorModel::sample_wrench(const Vector6& w_true) {
  if (!ft_active_) {
    out_ = w_true;
    ++samples_;
    return out_;
  }
  const long k = samples_;
  // 1. the sensor's low-pass
  Vector6 z;
  if (filter_on_) {
    if (k == 0) filter_y_ = w_true;
    else filter_y_ += alpha_ * (w_true - filter_y_);
    z = filter_y_;
  } else {
    z = w_true;
  }
  // 2. bias, drift, white noise
  if (bias_on_) z += params_.bias;
  if (drift_on_) {
    for (int i = 0; i < 6; ++i) drift_[i] = drift_a_ * drift_[i] + drift_gain_[i] * drift_rng_.normal();
    z += drift_;
  }
  if (noise_on_) {
    for (int i = 0; i < 6; ++i) z[i] += params_.noise_std[i] * noise_rng_.normal();
  }
  // 3. quantization
  if (quant_on_) {
    for (int i = 0; i < 6; ++i) {
      const double r = params_.resolution[i];
      if (r > 0.0) z[i] = r * std::round(z[i] / r);
    }
  }
  // 4. latency: ring of L + 1 samples; before it has filled, the first sample is repeated
  const int L = latency_ticks_;
  Vector6 v = z;
  if (L > 0) {
    const long n = L + 1;
    Eigen::Map<Vector6>(ring_.data() + 6 * (k % n)) = z;
    const long src = k >= L ? (k - L) % n : 0;
    v = Eigen::Map<const Vector6>(ring_.data() + 6 * src);
  }
  // 5. dropped samples: hold the last output (one uniform per sample, always drawn)
  last_dropped_ = false;
  if (params_.dropout > 0.0) {
    const double u = dropout_rng_.uniform();
    last_dropped_ = k > 0 && u < params_.dropout;
  }
  if (!last_dropped_) out_ = v;
  ++samples_;
  return out_;
}

void SensorModel::sample_joints() {
  if (!encoder_active_) return;
  for (int i = 0; i < kArmDof; ++i) dq_[i] = params_.q_noise_std[i] * encoder_rng_.normal();
  for (int i = 0; i < kArmDof; ++i) dqd_[i] = params_.qd_noise_std[i] * encoder_rng_.normal();
}

}  // namespace screwsim
