// The phase runner: the 1 kHz loop in C++.
//
// One control tick = `substeps` physics steps (timestep = control_period / substeps):
//
//   for k in 0 .. substeps-1:
//     mj_step1                      positions, velocities, M, bias, plugins' passive forces
//     if k == 0:
//       adapter.read -> RobotState  (F/T holds the last acceleration stage: one step old)
//       monitors.check              the first that triggers ends the phase (before control)
//       controller.compute -> ctrl  zero-order hold over the tick
//       log row (every log_every ticks)
//     force sources -> qfrc_applied (added for this step only, then removed)
//     mj_step2                      actuation, constraints, force sensors, integration
//     divergence check              see check_divergence() below
//
// The same tick() serves run() (the loop in C++, GIL released by the binding) and Python's
// tick-by-tick stepping. Nothing is allocated per tick: buffers are sized in the constructor
// and in begin().
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <string>
#include <vector>

#include "screwsim/control/controller.hpp"
#include "screwsim/sim/adapter.hpp"
#include "screwsim/sim/monitor.hpp"

namespace screwsim {

// Adds forces for one physics step: generalized forces to qfrc (nv), and/or Cartesian
// wrenches to xfrc (nbody x 6, like mjData.xfrc_applied: [force; torque] in {w} at the body's
// centre of mass). Forces on the tool must go through xfrc to be seen by the F/T sensor
// (MuJoCo's force/torque sensors see Cartesian external forces, not qfrc_applied).
class ForceSource {
 public:
  virtual ~ForceSource() = default;
  virtual void apply(const mjModel* m, const mjData* d, mjtNum* qfrc, mjtNum* xfrc) = 0;
};

// A constant wrench on a body, force and torque in {w}, force applied at a point fixed in the
// body (given in the body frame). Written to xfrc, so a sensor above the body sees it.
class BodyWrenchSource final : public ForceSource {
 public:
  BodyWrenchSource(const mjModel* m, int body, const Vector3& force_W, const Vector3& torque_W,
                   const Vector3& point_B);
  void apply(const mjModel* m, const mjData* d, mjtNum* qfrc, mjtNum* xfrc) override;

 private:
  int body_;
  Vector3 force_, torque_, point_B_;
};

// Divergence: a phase ends with reason kDiverged (label "diverged", detail says why) after the
// physics step in which any of these happens:
//   - MuJoCo raised a warning it did not have at the phase start: bad qpos / qvel / qacc (it
//     then resets the data), contact or constraint buffer full, bad ctrl;
//   - a non-finite qpos or qvel, or |qvel_i| > kMaxSpeed;
//   - kinetic energy 1/2 qvel' M qvel > kMaxKineticEnergy;
//   - a contact deeper than kMaxPenetration (dist < -kMaxPenetration);
// and before the step if the controller returns a non-finite torque.
inline constexpr double kMaxSpeed = 1.0e3;          // m/s or rad/s, any dof
inline constexpr double kMaxKineticEnergy = 1.0e3;  // J; the iiwa at full speed has < 50 J
inline constexpr double kMaxPenetration = 1.0e-3;   // m; contacts here penetrate by micrometres

// Log layout: one row per logged tick, columns in this order.
//   0        time (s)
//   1..7     q (rad)            8..14  qd (rad/s)        15..21 tau commanded (N m)
//   22..24   p_WP (m)           25..28 quat_WP (w x y z)
//   29..34   F_ext_A: rho_a in {a} [f; tau]
//   35..40   F_ext_P_W: external wrench in {w}, torque about {p}
//   41..43   p_WS screw (truth)  44..47 quat_WS screw (truth)
//   48..55   controller aux values
//   56..61   rho_a with perfect sensors, in the true {a} (truth; = 29..34 with no sensor model)
//   62..64   p_WP with perfect encoders (truth; = 22..24 with no sensor model)
//   65..67   the contacts' force on the tool in {w}, normal + friction (truth, MuJoCo's contacts)
// Columns 1..40 are what the controller saw (with a sensor model: the corrupted signals).
inline constexpr int kLogColumns = 68;
const std::vector<std::string>& log_column_names();

struct PhaseOptions {
  double duration = 1.0;  // s; the phase ends when it has run this long
  int log_every = 1;      // log one row every this many ticks (>= 1)
};

enum class ExitReason { kRunning, kMonitor, kDuration, kDiverged };

struct PhaseOutcome {
  ExitReason reason = ExitReason::kRunning;
  int monitor = -1;     // index of the monitor that ended the phase
  std::string label;    // its label, "duration", or "diverged"
  std::string detail;   // for divergence: what went wrong
  long ticks = 0;
  double t_start = 0.0, t_end = 0.0;
};

class Runner {
 public:
  // m, d must outlive the runner. control_period must be an integer multiple of the model's
  // timestep (within 1e-9 relative).
  Runner(const mjModel* m, mjData* d, double control_period);

  MujocoAdapter& adapter() { return adapter_; }
  int substeps() const { return substeps_; }
  // Change the physics time step between phases (the model's opt.timestep): control_period
  // must be an integer multiple of it. Throws std::invalid_argument otherwise, or mid-phase.
  void set_timestep(double dt);
  double control_period() const { return control_period_; }

  // Sensor faults (sensor_model.hpp), sampled every control tick; seed: the trial's.
  void set_sensor_model(const SensorParams& params, std::uint64_t seed) {
    adapter_.set_sensor_model(m_, params, control_period_, seed);
  }
  void clear_sensor_model() { adapter_.clear_sensor_model(); }

  void clear_force_sources() { sources_.clear(); }
  void add_force_source(ForceSource* s) { sources_.push_back(s); }

  // Run a whole phase.
  PhaseOutcome run(Controller& controller, const std::vector<Monitor*>& monitors,
                   const PhaseOptions& options);

  // Tick-by-tick: begin(), then tick() until it returns false, then outcome().
  void begin(Controller& controller, const std::vector<Monitor*>& monitors, const PhaseOptions& options);
  bool tick();
  const PhaseOutcome& outcome() const { return outcome_; }

  // Log of the last phase: rows x kLogColumns, row-major.
  const std::vector<double>& log() const { return log_; }
  long log_rows() const { return log_rows_; }

  const RobotState& state() const { return state_; }
  const Vector7& last_tau() const { return tau_; }

 private:
  bool check_divergence();
  void write_log_row();

  const mjModel* m_;
  mjData* d_;
  MujocoAdapter adapter_;
  double control_period_;
  int substeps_;
  std::vector<ForceSource*> sources_;
  std::vector<mjtNum> qfrc_ext_, qfrc_saved_, xfrc_ext_, xfrc_saved_, Mqvel_;

  // phase
  Controller* controller_ = nullptr;
  std::vector<Monitor*> monitors_;
  PhaseOptions options_;
  PhaseOutcome outcome_;
  long max_ticks_ = 0;
  int warnings_at_begin_[6] = {0, 0, 0, 0, 0, 0};
  RobotState state_;
  SceneTruth truth_;
  Vector7 tau_ = Vector7::Zero();
  std::vector<double> log_;
  long log_rows_ = 0;
  long log_capacity_ = 0;
};

}  // namespace screwsim
