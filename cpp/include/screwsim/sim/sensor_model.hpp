// Sensor faults: what a real F/T sensor and real joint encoders do to the signals a controller
// sees (issue 8). Off by default (the paper protocol); the adapter applies it inside
// MujocoAdapter::read(), so controllers and monitors only ever see the corrupted signals.
//
// F/T chain, once per sample k (the control tick, period dt), on the raw reading w_k (6) in
// the sensor frame {a} -- the physical sensor's output, before gravity compensation:
//
//   1. sensor low-pass     y_k = y_{k-1} + alpha (w_k - y_{k-1}),  alpha = 1 - exp(-2 pi f_c dt)
//                          (first-order, exact for w held over dt; y_0 = w_0; f_c = 0: y = w)
//   2. offsets and noise   z_k = y_k + b + d_k + sigma . n_k,       n_k ~ N(0, I) white
//      drift (Ornstein-Uhlenbeck, random walk for tau = inf), d_0 = 0:
//                          d_k = a d_{k-1} + q sqrt(tau (1 - a^2) / 2) . m_k,  a = exp(-dt / tau)
//                          d_k = d_{k-1} + q sqrt(dt) . m_k                      (tau = inf)
//                          q: intensity (N/sqrt(s)): after t << tau the drift has std q sqrt(t);
//                          the OU's stationary std is q sqrt(tau / 2)
//   3. quantization        u_k = r . round(z_k / r)    per axis with r > 0
//   4. latency             v_k = u_{k-L}               (L = latency / dt ticks; u_{k-L} = u_0
//                                                       while k < L: the sensor was on before)
//   5. dropped samples     out_k = out_{k-1} with probability p (k >= 1), else v_k
//
// Joint encoders, per sample:  q~ = q + sigma_q . e_k,  qd~ = qd + sigma_qd . e'_k  (white,
// independent). The adapter then evaluates the whole robot model (kinematics, Jacobians, M,
// bias) at (q~, qd~), as a real controller does from its encoders.
//
// Determinism: every random component has its own stream (xoshiro256** seeded by SplitMix64
// from (seed, stream id)), so a configuration gives the same draws whatever else is switched on
// (common random numbers across a sweep) and the same seed gives bit-identical signals. A
// stage that is off is skipped, so an all-zero configuration is the identity bit for bit.
// configure() allocates (the latency ring); sample() never does.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "screwsim/notation.hpp"

namespace screwsim {

struct SensorParams {
  // F/T, per axis of {a} [fx fy fz tx ty tz] (N; N m for the torques)
  Vector6 noise_std = Vector6::Zero();      // sigma of the white noise per sample, N
  Vector6 bias = Vector6::Zero();           // constant offset of the reading, N
  Vector6 drift_density = Vector6::Zero();  // drift intensity q, N / sqrt(s)
  double drift_time_constant = std::numeric_limits<double>::infinity();  // tau, s; inf: random walk
  Vector6 resolution = Vector6::Zero();     // quantization step r, N; 0: none
  double cutoff_hz = 0.0;                   // f_c of the sensor's first-order low-pass, Hz; 0: none
  double latency = 0.0;                     // s, a whole number of samples
  double dropout = 0.0;                     // probability p in [0, 1) that a sample is dropped
  // joint encoders, per joint j1..j7
  Vector7 q_noise_std = Vector7::Zero();    // rad
  Vector7 qd_noise_std = Vector7::Zero();   // rad/s

  // Throws std::invalid_argument naming the parameter, e.g. "noise_std[2] must be finite and
  // >= 0, got -1", "latency (0.0025 s) must be a whole number of samples of 0.001 s".
  void validate(double sample_period) const;
  bool ft_active() const;       // any F/T stage on
  bool encoder_active() const;  // any joint noise
  bool active() const { return ft_active() || encoder_active(); }
};

// A small, fast, portable generator (xoshiro256**), its state seeded by SplitMix64.
class RandomStream {
 public:
  RandomStream() { seed(0, 0); }
  void seed(std::uint64_t seed, std::uint64_t stream);
  std::uint64_t next();
  double uniform();   // [0, 1), 53 random bits
  double normal();    // N(0, 1), Box-Muller (pairs, the second value cached)

 private:
  std::uint64_t s_[4];
  double cached_ = 0.0;
  bool has_cached_ = false;
};

class SensorModel {
 public:
  SensorModel() = default;  // off: sample() is the identity

  // Validates (std::invalid_argument) and sizes the latency ring; then restart().
  void configure(const SensorParams& params, double sample_period, std::uint64_t seed);
  // Back to the state after configure(): same seed, zero drift, empty filter and ring.
  void restart();
  void clear() { *this = SensorModel(); }

  const SensorParams& params() const { return params_; }
  double sample_period() const { return dt_; }
  std::uint64_t seed() const { return seed_; }
  bool ft_active() const { return ft_active_; }
  bool encoder_active() const { return encoder_active_; }
  bool active() const { return ft_active_ || encoder_active_; }
  int latency_ticks() const { return latency_ticks_; }
  long samples() const { return samples_; }

  // One F/T sample: the true raw reading in, the sensor's output out (see the chain above).
  const Vector6& sample_wrench(const Vector6& w_true);
  // One encoder sample: the errors to add to q and qd (also kept in joint_error_q/qd()).
  void sample_joints();
  const Vector7& joint_error_q() const { return dq_; }
  const Vector7& joint_error_qd() const { return dqd_; }
  const Vector6& output() const { return out_; }   // the last sample_wrench() result
  const Vector6& drift() const { return drift_; }  // d_k
  bool last_dropped() const { return last_dropped_; }

 private:
  SensorParams params_;
  double dt_ = 1e-3;
  std::uint64_t seed_ = 0;
  bool ft_active_ = false, encoder_active_ = false;
  bool filter_on_ = false, noise_on_ = false, bias_on_ = false, drift_on_ = false, quant_on_ = false;
  double alpha_ = 1.0;
  double drift_a_ = 1.0;       // a
  Vector6 drift_gain_ = Vector6::Zero();  // q sqrt(tau (1 - a^2) / 2) or q sqrt(dt)
  int latency_ticks_ = 0;

  // state
  RandomStream noise_rng_, drift_rng_, dropout_rng_, encoder_rng_;
  Vector6 filter_y_ = Vector6::Zero();
  Vector6 drift_ = Vector6::Zero();
  Vector6 out_ = Vector6::Zero();
  std::vector<double> ring_;  // (L + 1) x 6
  long samples_ = 0;
  bool last_dropped_ = false;
  Vector7 dq_ = Vector7::Zero(), dqd_ = Vector7::Zero();
};

}  // namespace screwsim
