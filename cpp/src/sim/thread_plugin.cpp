// The "screwsim.thread" passive plugin: the thread-interaction model (thread/model.hpp) is the
// physics between the screw and the tapped hole. See plugins.hpp for the contract.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "screwsim/notation.hpp"
#include "screwsim/sim/plugins.hpp"
#include "screwsim/thread/model.hpp"

namespace screwsim {

namespace {

using thread::CalcThreadWrench;
using thread::ThreadData;
using thread::ThreadGeometry;
using thread::ThreadModel;
using thread::ThreadSettings;
using thread::ThreadWrench;

const char* kAttributes[] = {"pitch",      "major_radius", "minor_radius", "length",
                             "hole_major_radius", "hole_minor_radius", "hole_depth",
                             "stiffness",  "friction",     "sections",     "hole_site",
                             "refine",     "bearing_friction", "slip_velocity",
                             "compliance"};

// The friction of the screw's turn about its own axis: the thread's flanks and the head's
// bearing face, each Coulomb's law regularized below a slip speed v_slip (m/s, at the
// contact), summed over contacts k at radius r_k from the axis with normal force N_k:
//   tau = -sum_k mu_k N_k r_k w / sqrt(w^2 + (v_slip / r_k)^2),  w the screw's spin (rad/s).
// Its slope c = sum_k mu_k N_k r_k / sqrt(w^2 + (v_slip / r_k)^2) (>= -dtau/dw) is written to
// the spin dof's dof_damping, which MuJoCo's implicit integrators treat implicitly, and the
// force itself is applied explicitly (the damper's own explicit term is cancelled): the step
// is then (I + dt c) dw = dt (tau_other + tau(w)), stable for any c, and in steady sliding
// the torque is exactly Coulomb's. At rest (below v_slip) it is a damper of slope
// mu N r^2 / v_slip: a load below the capacity creeps at most v_slip / r (rad/s).
class ThreadPlugin {
 public:
  ThreadPlugin(const mjModel* m, int instance, const ThreadGeometry& screw, const ThreadGeometry& hole,
               const ThreadSettings& normal_only, double friction, double bearing_friction,
               double slip_velocity, int body, int hole_site)
      : model_(screw, hole, normal_only), data_(model_), friction_(friction),
        bearing_friction_(bearing_friction), slip_velocity_(slip_velocity), body_(body),
        hole_site_(hole_site), jacp_(3 * static_cast<size_t>(m->nv)), jacr_(3 * static_cast<size_t>(m->nv)) {
    const int jnt = static_cast<int>(m->body_jntadr[body]);
    spin_dof_ = static_cast<int>(m->jnt_dofadr[jnt]) + 5;  // free joint: rotation about local z
    (void)instance;
  }

  void compute(const mjModel* m, mjData* d, int instance) {
    // X_hs from the screw body's frame ({s}) and the hole site ({h})
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R_WH(d->site_xmat + 9 * hole_site_);
    const Eigen::Map<const Vector3> p_WH(d->site_xpos + 3 * hole_site_);
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R_WS(d->xmat + 9 * body_);
    const Eigen::Map<const Vector3> p_WS(d->xpos + 3 * body_);
    Isometry3 X_hs = Isometry3::Identity();
    X_hs.linear() = R_WH.transpose() * R_WS;
    X_hs.translation() = R_WH.transpose() * (p_WS - p_WH);
    // twist of {s} relative to the (fixed) hole, expressed in {h}
    mj_jac(m, d, jacp_.data(), jacr_.data(), p_WS.data(), body_);
    const int nv = static_cast<int>(m->nv);
    Vector3 v = Vector3::Zero(), w = Vector3::Zero();
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < nv; ++k) {
        v[r] += jacp_[r * nv + k] * d->qvel[k];
        w[r] += jacr_[r * nv + k] * d->qvel[k];
      }
    }
    Vector6 V_hs;
    V_hs.head<3>() = R_WH.transpose() * v;
    V_hs.tail<3>() = R_WH.transpose() * w;
    CalcThreadWrench(model_, X_hs, V_hs, &data_, &out_);
    const Vector3 f_W = R_WH * out_.F_s_h.head<3>();
    const Vector3 tau_W = R_WH * out_.F_s_h.tail<3>();
    mj_applyFT(m, d, f_W.data(), tau_W.data(), p_WS.data(), body_, d->qfrc_passive);

    // the spin's friction: the thread's (one contact at the pieces' mean radius) and the
    // bearing's (each contact of the head with a fixed body, at its own radius)
    const double spin = d->qvel[spin_dof_];  // about {s}'s z, the hole is fixed
    const double vs2 = slip_velocity_ * slip_velocity_;
    double torque = 0.0, slope = 0.0, bearing_load = 0.0;
    auto add = [&](double capacity, double radius) {  // capacity mu N r (N m), radius (m)
      if (!(capacity > 0.0) || !(radius > 0.0)) return;
      const double c = capacity / std::sqrt(spin * spin + vs2 / (radius * radius));
      torque -= c * spin;
      slope += c;
    };
    const double capacity = friction_ * out_.normal_sum * out_.contact_radius;
    add(capacity, out_.contact_radius);
    const Vector3 axis = R_WS.col(2);
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (!is_bearing(m, c)) continue;
      const double fn = stored_normal_force(c);
      if (fn <= 0.0) continue;
      const Vector3 q = Vector3(c.pos[0], c.pos[1], c.pos[2]) - p_WS;
      const double radius = (q - q.dot(axis) * axis).norm();
      bearing_load += fn;
      add(bearing_friction_ * fn * radius, radius);
    }
    // implicit slope: MuJoCo's damper applied -dof_damping * qvel with last step's value,
    // whose friction part (slope_) is taken back out; the user's own damping stays
    mjtNum& damping = const_cast<mjModel*>(m)->dof_damping[spin_dof_];
    double base = damping;
    if (damping == written_) {
      base = damping - slope_;
      d->qfrc_passive[spin_dof_] += slope_ * spin;
    }
    d->qfrc_passive[spin_dof_] += torque;
    damping = base + slope;
    written_ = damping;
    slope_ = slope;

    mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
    for (int i = 0; i < 6; ++i) state[i] = out_.F_s_h[i];
    state[6] = out_.normal_sum;
    state[7] = out_.contact_radius;
    state[8] = capacity;
    state[9] = bearing_load;
    state[10] = torque;
  }

  // After integration: this step's bearing normal forces, for the next step's friction.
  void advance(const mjModel* m, const mjData* d) {
    stored_.clear();
    mjtNum f6[6];
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (!is_bearing(m, c) || c.efc_address < 0) continue;
      mj_contactForce(m, d, i, f6);
      if (f6[0] > 0.0) stored_.push_back({c.geom[0], c.geom[1], f6[0]});
    }
  }

  void reset(const mjModel* m) {
    mjtNum& damping = const_cast<mjModel*>(m)->dof_damping[spin_dof_];
    if (damping == written_) damping -= slope_;
    slope_ = 0.0;
    written_ = -1.0;
    stored_.clear();
  }

 private:
  struct Stored {
    int geom1, geom2;
    double normal_force;
  };
  // a contact of the screw with a fixed body (the head's bearing on the substrate)
  bool is_bearing(const mjModel* m, const mjContact& c) const {
    if (c.exclude != 0 || c.geom[0] < 0 || c.geom[1] < 0) return false;
    const int b1 = m->geom_bodyid[c.geom[0]], b2 = m->geom_bodyid[c.geom[1]];
    if (b1 == body_) return m->body_weldid[b2] == 0;
    if (b2 == body_) return m->body_weldid[b1] == 0;
    return false;
  }
  double stored_normal_force(const mjContact& c) const {
    for (const Stored& s : stored_) {
      if (s.geom1 == c.geom[0] && s.geom2 == c.geom[1]) return s.normal_force;
    }
    return 0.0;
  }

  ThreadModel model_;
  ThreadData data_;
  ThreadWrench out_;
  double friction_, bearing_friction_, slip_velocity_;
  int body_, hole_site_, spin_dof_ = -1;
  double slope_ = 0.0, written_ = -1.0;
  std::vector<Stored> stored_;
  std::vector<mjtNum> jacp_, jacr_;
};

double number(const mjModel* m, int instance, const char* key) {
  const char* s = mj_getPluginConfig(m, instance, key);
  if (s == nullptr || s[0] == '\0') throw std::invalid_argument(std::string("missing config '") + key + "'");
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || !std::isfinite(v)) throw std::invalid_argument(std::string("config '") + key + "' is not a number");
  return v;
}

// A config value that must be a whole number (no silent truncation of "2.5").
int integer(const mjModel* m, int instance, const char* key) {
  const double v = number(m, instance, key);
  if (v != std::floor(v) || std::abs(v) > 1e9) {
    throw std::invalid_argument(std::string("config '") + key + "' must be an integer");
  }
  return static_cast<int>(v);
}

ThreadPlugin* instance_of(const mjData* d, int instance) {
  return reinterpret_cast<ThreadPlugin*>(d->plugin_data[instance]);
}

int thread_init(const mjModel* m, mjData* d, int instance) {
  try {
    int body = -1;
    for (int b = 0; b < m->nbody; ++b) {
      if (m->body_plugin[b] == instance) body = b;
    }
    if (body < 0) throw std::invalid_argument("the plugin must be attached to the screw's body");
    const int jnt = static_cast<int>(m->body_jntadr[body]);
    if (jnt < 0 || m->jnt_type[jnt] != mjJNT_FREE) throw std::invalid_argument("the screw must be a free body");
    const char* site = mj_getPluginConfig(m, instance, "hole_site");
    const int hole_site = mj_name2id(m, mjOBJ_SITE, (site && site[0]) ? site : "hole");
    if (hole_site < 0) throw std::invalid_argument("no hole site");
    ThreadGeometry screw, hole;
    screw.pitch = hole.pitch = number(m, instance, "pitch");
    screw.major_radius = number(m, instance, "major_radius");
    screw.minor_radius = number(m, instance, "minor_radius");
    screw.length = number(m, instance, "length");
    hole.major_radius = number(m, instance, "hole_major_radius");
    hole.minor_radius = number(m, instance, "hole_minor_radius");
    hole.length = number(m, instance, "hole_depth");
    ThreadSettings settings;
    settings.stiffness = number(m, instance, "stiffness");
    settings.friction = 0.0;  // normal forces here; the spin's friction in ThreadPlugin
    settings.sections = integer(m, instance, "sections");
    {  // optional: the library's default when absent
      const char* r = mj_getPluginConfig(m, instance, "refine");
      settings.refine = (r == nullptr || r[0] == '\0') ? thread::kDefaultRefine
                                                        : integer(m, instance, "refine");
    }
    const double mu = number(m, instance, "friction");
    if (!(mu >= 0.0)) throw std::invalid_argument("friction must be >= 0");
    auto optional = [&](const char* key, double fallback) {
      const char* v = mj_getPluginConfig(m, instance, key);
      return (v == nullptr || v[0] == '\0') ? fallback : number(m, instance, key);
    };
    // the load distribution over the turns (thread/compliance.hpp): 1 on, 0 rigid
    const double comp = optional("compliance", 0.0);
    if (comp != 0.0 && comp != 1.0) throw std::invalid_argument("compliance must be 0 or 1");
    settings.compliance = comp == 1.0;
    const double mu_b = optional("bearing_friction", 0.0);
    if (!(mu_b >= 0.0)) throw std::invalid_argument("bearing_friction must be >= 0");
    const double v_slip = optional("slip_velocity", 1e-6);
    if (!(v_slip > 0.0)) throw std::invalid_argument("slip_velocity must be > 0");
    d->plugin_data[instance] = reinterpret_cast<uintptr_t>(
        new ThreadPlugin(m, instance, screw, hole, settings, mu, mu_b, v_slip, body, hole_site));
  } catch (const std::exception& e) {
    mju_warning("screwsim.thread: %s", e.what());
    return -1;
  }
  return 0;
}

void thread_destroy(mjData* d, int instance) {
  delete instance_of(d, instance);
  d->plugin_data[instance] = 0;
}

void thread_copy(mjData* dest, const mjModel*, const mjData* src, int instance) {
  dest->plugin_data[instance] = reinterpret_cast<uintptr_t>(new ThreadPlugin(*instance_of(src, instance)));
}

void thread_reset(const mjModel* m, mjtNum* state, void* data, int) {
  std::fill(state, state + kThreadStateSize, 0.0);
  if (data) reinterpret_cast<ThreadPlugin*>(data)->reset(m);
}

void thread_compute(const mjModel* m, mjData* d, int instance, int capability) {
  if (capability & mjPLUGIN_PASSIVE) instance_of(d, instance)->compute(m, d, instance);
}

void thread_advance(const mjModel* m, mjData* d, int instance) {
  instance_of(d, instance)->advance(m, d);
}

}  // namespace

void register_thread_plugin() {
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = kThreadPluginName;
  p.capabilityflags = mjPLUGIN_PASSIVE;
  p.nattribute = sizeof(kAttributes) / sizeof(kAttributes[0]);
  p.attributes = kAttributes;
  p.nstate = +[](const mjModel*, int) { return kThreadStateSize; };
  p.init = thread_init;
  p.destroy = thread_destroy;
  p.copy = thread_copy;
  p.reset = thread_reset;
  p.compute = thread_compute;
  p.advance = thread_advance;
  mjp_registerPlugin(&p);
}

}  // namespace screwsim
