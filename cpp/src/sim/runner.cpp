#include "screwsim/sim/runner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace screwsim {

namespace {
constexpr int kWatched = 6;
constexpr int kWatchedWarnings[kWatched] = {mjWARN_BADQPOS,     mjWARN_BADQVEL,   mjWARN_BADQACC,
                                            mjWARN_CONTACTFULL, mjWARN_CNSTRFULL, mjWARN_BADCTRL};
const char* const kWarningText[kWatched] = {"bad qpos (simulation reset by MuJoCo)",
                                            "bad qvel (simulation reset by MuJoCo)",
                                            "bad qacc (simulation reset by MuJoCo)",
                                            "contact buffer full",
                                            "constraint buffer full",
                                            "bad ctrl"};
}  // namespace

const std::vector<std::string>& log_column_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n{"time"};
    for (int i = 1; i <= 7; ++i) n.push_back("q" + std::to_string(i));
    for (int i = 1; i <= 7; ++i) n.push_back("qd" + std::to_string(i));
    for (int i = 1; i <= 7; ++i) n.push_back("tau" + std::to_string(i));
    for (const char* c : {"p_x", "p_y", "p_z", "quat_w", "quat_x", "quat_y", "quat_z"}) n.push_back(c);
    for (const char* c : {"Fa_fx", "Fa_fy", "Fa_fz", "Fa_tx", "Fa_ty", "Fa_tz"}) n.push_back(c);
    for (const char* c : {"Fw_fx", "Fw_fy", "Fw_fz", "Fw_tx", "Fw_ty", "Fw_tz"}) n.push_back(c);
    for (const char* c : {"screw_x", "screw_y", "screw_z", "screw_qw", "screw_qx", "screw_qy", "screw_qz"})
      n.push_back(c);
    for (int i = 0; i < kAuxSize; ++i) n.push_back("aux" + std::to_string(i));
    for (const char* c : {"Fa_true_fx", "Fa_true_fy", "Fa_true_fz", "Fa_true_tx", "Fa_true_ty", "Fa_true_tz"})
      n.push_back(c);
    for (const char* c : {"p_true_x", "p_true_y", "p_true_z"}) n.push_back(c);
    for (const char* c : {"Fc_true_fx", "Fc_true_fy", "Fc_true_fz"}) n.push_back(c);
    return n;
  }();
  return names;
}

BodyWrenchSource::BodyWrenchSource(const mjModel* m, int body, const Vector3& force_W,
                                   const Vector3& torque_W, const Vector3& point_B)
    : body_(body), force_(force_W), torque_(torque_W), point_B_(point_B) {
  if (body < 0 || body >= m->nbody) throw std::invalid_argument("body id out of range");
  if (!force_W.allFinite() || !torque_W.allFinite() || !point_B.allFinite())
    throw std::invalid_argument("force, torque and point must be finite");
}

void BodyWrenchSource::apply(const mjModel*, const mjData* d, mjtNum*, mjtNum* xfrc) {
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * body_);
  const Eigen::Map<const Vector3> p(d->xpos + 3 * body_);
  const Eigen::Map<const Vector3> com(d->xipos + 3 * body_);
  const Vector3 point = p + R * point_B_;
  Eigen::Map<Vector6> w(xfrc + 6 * body_);
  w.head<3>() += force_;
  w.tail<3>() += torque_ + (point - com).cross(force_);
}

Runner::Runner(const mjModel* m, mjData* d, double control_period)
    : m_(m), d_(d), adapter_(m), control_period_(control_period), qfrc_ext_(static_cast<size_t>(m->nv)),
      qfrc_saved_(static_cast<size_t>(m->nv)), xfrc_ext_(static_cast<size_t>(6 * m->nbody)),
      xfrc_saved_(static_cast<size_t>(6 * m->nbody)), Mqvel_(static_cast<size_t>(m->nv)) {
  const double dt = m->opt.timestep;
  if (!(control_period > 0.0) || !std::isfinite(control_period))
    throw std::invalid_argument("control_period must be finite and > 0");
  const double ratio = control_period / dt;
  substeps_ = static_cast<int>(std::lround(ratio));
  if (substeps_ < 1 || std::abs(ratio - substeps_) > 1e-9 * ratio)
    throw std::invalid_argument("control_period (" + std::to_string(control_period) +
                                ") must be an integer multiple of the model timestep (" +
                                std::to_string(dt) + ")");
}

void Runner::set_timestep(double dt) {
  if (controller_ != nullptr && outcome_.reason == ExitReason::kRunning)
    throw std::invalid_argument("the time step cannot change during a phase");
  if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("timestep must be finite and > 0");
  const double ratio = control_period_ / dt;
  const int n = static_cast<int>(std::lround(ratio));
  if (n < 1 || std::abs(ratio - n) > 1e-9 * ratio)
    throw std::invalid_argument("control_period (" + std::to_string(control_period_) +
                                ") must be an integer multiple of the timestep (" + std::to_string(dt) + ")");
  const_cast<mjModel*>(m_)->opt.timestep = dt;
  substeps_ = n;
}

PhaseOutcome Runner::run(Controller& controller, const std::vector<Monitor*>& monitors,
                         const PhaseOptions& options) {
  begin(controller, monitors, options);
  while (tick()) {
  }
  return outcome_;
}

void Runner::begin(Controller& controller, const std::vector<Monitor*>& monitors,
                   const PhaseOptions& options) {
  if (!(options.duration > 0.0) || !std::isfinite(options.duration))
    throw std::invalid_argument("duration must be finite and > 0");
  if (options.log_every < 1) throw std::invalid_argument("log_every must be >= 1");
  controller_ = &controller;
  monitors_ = monitors;
  options_ = options;
  outcome_ = PhaseOutcome{};
  outcome_.t_start = d_->time;
  max_ticks_ = std::lround(options.duration / control_period_);
  if (max_ticks_ < 1) max_ticks_ = 1;
  for (int i = 0; i < kWatched; ++i) warnings_at_begin_[i] = d_->warning[kWatchedWarnings[i]].number;
  log_capacity_ = max_ticks_ / options.log_every + 2;
  log_.assign(static_cast<size_t>(log_capacity_ * kLogColumns), 0.0);
  log_rows_ = 0;
}

bool Runner::check_divergence() {
  for (int i = 0; i < kWatched; ++i) {
    if (d_->warning[kWatchedWarnings[i]].number != warnings_at_begin_[i]) {
      outcome_.detail = std::string("MuJoCo warning: ") + kWarningText[i];
      return true;
    }
  }
  for (int i = 0; i < m_->nq; ++i) {
    if (!std::isfinite(d_->qpos[i])) {
      outcome_.detail = "non-finite qpos[" + std::to_string(i) + "]";
      return true;
    }
  }
  for (int i = 0; i < m_->nv; ++i) {
    if (!std::isfinite(d_->qvel[i]) || std::abs(d_->qvel[i]) > kMaxSpeed) {
      outcome_.detail = "qvel[" + std::to_string(i) + "] = " + std::to_string(d_->qvel[i]) +
                        " exceeds " + std::to_string(kMaxSpeed);
      return true;
    }
  }
  // qM is that of this step's position stage; close enough to flag a blow-up
  mj_mulM(m_, d_, Mqvel_.data(), d_->qvel);
  double kinetic = 0.0;
  for (int i = 0; i < m_->nv; ++i) kinetic += 0.5 * d_->qvel[i] * Mqvel_[i];
  if (!(kinetic <= kMaxKineticEnergy)) {
    outcome_.detail = "kinetic energy " + std::to_string(kinetic) + " J exceeds " +
                      std::to_string(kMaxKineticEnergy) + " J";
    return true;
  }
  for (int i = 0; i < d_->ncon; ++i) {
    const mjContact& c = d_->contact[i];
    if (c.dist < -kMaxPenetration) {
      auto name = [this](int g) {
        const char* n = mj_id2name(m_, mjOBJ_GEOM, g);
        return n ? std::string(n) : "#" + std::to_string(g);
      };
      outcome_.detail = "contact between geoms '" + name(c.geom[0]) + "' and '" + name(c.geom[1]) +
                        "' penetrates " + std::to_string(-c.dist * 1e3) + " mm (limit " +
                        std::to_string(kMaxPenetration * 1e3) + " mm)";
      return true;
    }
  }
  return false;
}

void Runner::write_log_row() {
  if (log_rows_ >= log_capacity_) return;
  double* r = log_.data() + log_rows_ * kLogColumns;
  const RobotState& s = state_;
  r[0] = s.time;
  for (int i = 0; i < 7; ++i) {
    r[1 + i] = s.q[i];
    r[8 + i] = s.qd[i];
    r[15 + i] = tau_[i];
  }
  for (int i = 0; i < 3; ++i) r[22 + i] = s.p_WP[i];
  const Eigen::Quaterniond quat(s.R_WP);
  r[25] = quat.w(); r[26] = quat.x(); r[27] = quat.y(); r[28] = quat.z();
  for (int i = 0; i < 6; ++i) {
    r[29 + i] = s.F_ext_A[i];
    r[35 + i] = s.F_ext_P_W[i];
  }
  adapter_.read_truth(d_, truth_);
  for (int i = 0; i < 3; ++i) r[41 + i] = truth_.p_WS[i];
  for (int i = 0; i < 4; ++i) r[44 + i] = truth_.quat_WS[i];
  double aux[kAuxSize] = {0};
  controller_->aux(aux);
  for (int i = 0; i < kAuxSize; ++i) r[48 + i] = aux[i];
  for (int i = 0; i < 6; ++i) r[56 + i] = truth_.F_ext_A[i];
  for (int i = 0; i < 3; ++i) r[62 + i] = truth_.p_WP[i];
  for (int i = 0; i < 3; ++i) r[65 + i] = truth_.F_contact_W[i];
  ++log_rows_;
}

bool Runner::tick() {
  if (outcome_.reason != ExitReason::kRunning) return false;
  if (controller_ == nullptr) throw std::logic_error("Runner::tick() called before begin()");
  const int nv = static_cast<int>(m_->nv);
  for (int k = 0; k < substeps_; ++k) {
    mj_step1(m_, d_);
    if (k == 0) {
      adapter_.read(m_, d_, state_);
      if (outcome_.ticks == 0) {
        controller_->reset(state_);
        for (Monitor* mon : monitors_) mon->reset(state_);
      }
      for (size_t i = 0; i < monitors_.size(); ++i) {
        if (monitors_[i]->check(state_)) {
          outcome_.reason = ExitReason::kMonitor;
          outcome_.monitor = static_cast<int>(i);
          outcome_.label = monitors_[i]->label();
        }
        if (outcome_.reason != ExitReason::kRunning) break;
      }
      if (outcome_.reason == ExitReason::kRunning && outcome_.ticks >= max_ticks_) {
        outcome_.reason = ExitReason::kDuration;
        outcome_.label = "duration";
      }
      if (outcome_.reason != ExitReason::kRunning) {
        outcome_.t_end = d_->time;
        write_log_row();
        return false;
      }
      controller_->compute(state_, control_period_, tau_);
      if (!tau_.allFinite()) {
        outcome_.reason = ExitReason::kDiverged;
        outcome_.label = "diverged";
        outcome_.detail = "controller '" + controller_->name() + "' returned a non-finite torque";
        outcome_.t_end = d_->time;
        return false;
      }
      for (int i = 0; i < kArmDof; ++i) d_->ctrl[adapter_.index().arm_actuator[i]] = tau_[i];
      if (outcome_.ticks % options_.log_every == 0) write_log_row();
    }
    const double t_step = d_->time;
    if (!sources_.empty()) {
      // add the sources' forces for this step only; restore what the user had set
      const int nx = 6 * static_cast<int>(m_->nbody);
      std::fill(qfrc_ext_.begin(), qfrc_ext_.end(), 0.0);
      std::fill(xfrc_ext_.begin(), xfrc_ext_.end(), 0.0);
      for (ForceSource* s : sources_) s->apply(m_, d_, qfrc_ext_.data(), xfrc_ext_.data());
      for (int i = 0; i < nv; ++i) {
        qfrc_saved_[i] = d_->qfrc_applied[i];
        d_->qfrc_applied[i] += qfrc_ext_[i];
      }
      for (int i = 0; i < nx; ++i) {
        xfrc_saved_[i] = d_->xfrc_applied[i];
        d_->xfrc_applied[i] += xfrc_ext_[i];
      }
      mj_step2(m_, d_);
      std::copy(qfrc_saved_.begin(), qfrc_saved_.end(), d_->qfrc_applied);
      std::copy(xfrc_saved_.begin(), xfrc_saved_.end(), d_->xfrc_applied);
    } else {
      mj_step2(m_, d_);
    }
    if (check_divergence()) {
      outcome_.reason = ExitReason::kDiverged;
      outcome_.label = "diverged";
      outcome_.t_end = t_step + m_->opt.timestep;  // not d->time: MuJoCo may have reset it
      ++outcome_.ticks;
      return false;
    }
  }
  ++outcome_.ticks;
  return true;
}

}  // namespace screwsim
