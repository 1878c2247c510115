// The "screwsim.friction" passive plugin (see plugins.hpp for the model).
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "screwsim/notation.hpp"
#include "screwsim/sim/plugins.hpp"

namespace screwsim {

namespace {

// A contact of the last physics step with its normal force.
struct StoredContact {
  int geom1, geom2;
  Vector3 pos;
  double normal_force;
};

class ContactFriction {
 public:
  ContactFriction(const mjModel* m, double v_eps, double kappa, int tool_body)
      : v_eps_(v_eps), kappa_(kappa), tool_body_(tool_body) {
    const size_t nv = static_cast<size_t>(m->nv);
    jac1_.resize(3 * nv);
    jac2_.resize(3 * nv);
    u_.resize(nv);
    x_.resize(nv);
    M_full_.resize(nv * nv);
    H_ = Eigen::MatrixXd::Zero(m->nv, m->nv);
    llt_ = Eigen::LLT<Eigen::MatrixXd>(m->nv);
    stored_.reserve(64);
    pairs_.reserve(16);
  }

  // mj_passive: add friction forces to qfrc_passive, record the tool's friction wrench.
  void compute(const mjModel* m, mjData* d, int instance) {
    mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
    std::fill(state, state + 6, 0.0);  // [6, 9) is advance()'s
    const int nv = static_cast<int>(m->nv);
    const double dt = m->opt.timestep;
    // friction contacts per body pair: their explicit dampers add up on the same bodies, so
    // each gets its share of the stability budget
    pairs_.clear();
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (!active(c)) continue;
      const auto key = body_pair(m, c);
      bool found = false;
      for (auto& pc : pairs_) {
        if (pc.first == key) {
          ++pc.second;
          found = true;
        }
      }
      if (!found) pairs_.push_back({key, 1});
    }
    factored_ = false;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (!active(c)) continue;
      const double fn = stored_normal_force(c);
      if (fn <= 0.0) continue;
      if (!factored_) factor_step_matrix(m, d);
      int share = 1;
      const auto key = body_pair(m, c);
      for (const auto& pc : pairs_) {
        if (pc.first == key) share = pc.second;
      }
      const double mu = c.friction[0];
      const int b1 = m->geom_bodyid[c.geom[0]], b2 = m->geom_bodyid[c.geom[1]];
      const Vector3 p(c.pos[0], c.pos[1], c.pos[2]);
      const Vector3 n(c.frame[0], c.frame[1], c.frame[2]);
      // relative velocity of body 2's material point at p with respect to body 1's
      mj_jac(m, d, jac1_.data(), nullptr, p.data(), b1);
      mj_jac(m, d, jac2_.data(), nullptr, p.data(), b2);
      Vector3 v = Vector3::Zero();
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < nv; ++k) v[r] += (jac2_[r * nv + k] - jac1_[r * nv + k]) * d->qvel[k];
      }
      const Vector3 vt = v - v.dot(n) * n;
      const double speed = vt.norm();
      if (!(speed > 0.0)) continue;
      const Vector3 t = vt / speed;
      // inverse effective mass along t: w = t^T (J2 - J1) M^-1 (J2 - J1)^T t
      for (int k = 0; k < nv; ++k) {
        double s = 0.0;
        for (int r = 0; r < 3; ++r) s += (jac2_[r * nv + k] - jac1_[r * nv + k]) * t[r];
        u_[k] = s;
      }
      // (M + dt D)^-1: the implicit step's matrix, with the dofs' damping (implicitfast
      // integrates dof_damping implicitly): what the explicit damper has to stay stable against
      if (factored_ok_) {
        Eigen::Map<Eigen::VectorXd> u(u_.data(), nv), x(x_.data(), nv);
        x = u;
        llt_.solveInPlace(x);
      } else {
        mj_solveM(m, d, x_.data(), u_.data(), 1);
      }
      double w = 0.0;
      for (int k = 0; k < nv; ++k) w += u_[k] * x_[k];
      const double v_eps = std::max(v_eps_, share * mu * fn * dt * w / (2.0 * kappa_));
      const Vector3 f2 = -mu * fn * vt / std::max(speed, v_eps);
      const Vector3 f1 = -f2;
      const Vector3 zero = Vector3::Zero();
      mj_applyFT(m, d, f2.data(), zero.data(), p.data(), b2, d->qfrc_passive);
      mj_applyFT(m, d, f1.data(), zero.data(), p.data(), b1, d->qfrc_passive);
      for (int side = 0; side < 2; ++side) {
        const int b = side ? b2 : b1;
        if (b != tool_body_) continue;
        const Vector3& f = side ? f2 : f1;
        const Vector3 o(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
        const Vector3 tau = (p - o).cross(f);
        for (int r = 0; r < 3; ++r) {
          state[r] += f[r];
          state[3 + r] += tau[r];
        }
      }
    }
  }

  // Factor H = M + dt diag(dof_damping) (dense; the scene has ~15 dofs) for this step.
  void factor_step_matrix(const mjModel* m, const mjData* d) {
    const int nv = static_cast<int>(m->nv);
    mj_fullM(m, d, M_full_.data());
    for (int r = 0; r < nv; ++r) {
      for (int k = 0; k < nv; ++k) H_(r, k) = M_full_[r * nv + k];
      H_(r, r) += m->opt.timestep * m->dof_damping[r];
    }
    llt_.compute(H_);
    factored_ = true;
    factored_ok_ = llt_.info() == Eigen::Success;
  }

  // After integration: remember this step's normal forces for the next step, and record the
  // contacts' force on the tool (in {w}; for scoring, state[6..8]).
  void advance(const mjModel* m, mjData* d, int instance) {
    stored_.clear();
    Vector3 f_tool = Vector3::Zero();
    mjtNum f6[6];
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (c.exclude != 0 || c.efc_address < 0 || c.geom[0] < 0 || c.geom[1] < 0) continue;
      const bool friction = c.dim == 1 && c.friction[0] > 0.0;
      const int b1 = m->geom_bodyid[c.geom[0]], b2 = m->geom_bodyid[c.geom[1]];
      const bool tool = (b1 == tool_body_) != (b2 == tool_body_);
      if (!friction && !tool) continue;
      mj_contactForce(m, d, i, f6);
      if (tool) {
        // f6 is geom 1's force on geom 2 in the contact frame (rows: normal, tangents)
        Vector3 f_W = Vector3::Zero();
        for (int k = 0; k < std::min(c.dim, 3); ++k) {
          f_W += f6[k] * Vector3(c.frame[3 * k], c.frame[3 * k + 1], c.frame[3 * k + 2]);
        }
        f_tool += b2 == tool_body_ ? f_W : Vector3(-f_W);
      }
      if (friction && f6[0] > 0.0) {
        stored_.push_back({c.geom[0], c.geom[1], Vector3(c.pos[0], c.pos[1], c.pos[2]), f6[0]});
      }
    }
    mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
    for (int r = 0; r < 3; ++r) state[6 + r] = f_tool[r];
  }

  void reset() { stored_.clear(); }

 private:
  static bool active(const mjContact& c) {
    return c.dim == 1 && c.exclude == 0 && c.friction[0] > 0.0 && c.geom[0] >= 0 && c.geom[1] >= 0;
  }
  static std::pair<int, int> body_pair(const mjModel* m, const mjContact& c) {
    const int a = m->geom_bodyid[c.geom[0]], b = m->geom_bodyid[c.geom[1]];
    return a < b ? std::make_pair(a, b) : std::make_pair(b, a);
  }

  // Normal force of the nearest contact of the same geom pair in the last step (within 2 mm).
  double stored_normal_force(const mjContact& c) const {
    double best = 4e-6, fn = 0.0;  // squared distance limit
    for (const StoredContact& s : stored_) {
      if (s.geom1 != c.geom[0] || s.geom2 != c.geom[1]) continue;
      const double d2 = (s.pos - Vector3(c.pos[0], c.pos[1], c.pos[2])).squaredNorm();
      if (d2 < best) {
        best = d2;
        fn = s.normal_force;
      }
    }
    return fn;
  }

  double v_eps_, kappa_;
  int tool_body_;
  std::vector<StoredContact> stored_;
  std::vector<std::pair<std::pair<int, int>, int>> pairs_;
  std::vector<mjtNum> jac1_, jac2_, u_, x_, M_full_;
  Eigen::MatrixXd H_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  bool factored_ = false, factored_ok_ = false;
};

const char* kAttributes[] = {"velocity_eps", "stability", "tool_body"};

double config_number(const mjModel* m, int instance, const char* key, double fallback) {
  const char* s = mj_getPluginConfig(m, instance, key);
  if (s == nullptr || s[0] == '\0') return fallback;
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || !std::isfinite(v)) return std::nan("");
  return v;
}

ContactFriction* instance_of(const mjData* d, int instance) {
  return reinterpret_cast<ContactFriction*>(d->plugin_data[instance]);
}

int friction_init(const mjModel* m, mjData* d, int instance) {
  const double v_eps = config_number(m, instance, "velocity_eps", 1e-4);
  const double kappa = config_number(m, instance, "stability", 0.5);
  if (!(v_eps > 0.0) || !(kappa > 0.0 && kappa <= 1.0)) {
    mju_warning("screwsim.friction: velocity_eps must be > 0 and stability in (0, 1]");
    return -1;
  }
  const char* tool = mj_getPluginConfig(m, instance, "tool_body");
  const int body = mj_name2id(m, mjOBJ_BODY, (tool && tool[0]) ? tool : "screwdriver");
  d->plugin_data[instance] = reinterpret_cast<uintptr_t>(new ContactFriction(m, v_eps, kappa, body));
  return 0;
}

void friction_destroy(mjData* d, int instance) {
  delete instance_of(d, instance);
  d->plugin_data[instance] = 0;
}

void friction_copy(mjData* dest, const mjModel*, const mjData* src, int instance) {
  dest->plugin_data[instance] = reinterpret_cast<uintptr_t>(new ContactFriction(*instance_of(src, instance)));
}

void friction_reset(const mjModel*, mjtNum* state, void* data, int) {
  std::fill(state, state + kFrictionStateSize, 0.0);
  if (data) reinterpret_cast<ContactFriction*>(data)->reset();
}

void friction_compute(const mjModel* m, mjData* d, int instance, int capability) {
  if (capability & mjPLUGIN_PASSIVE) instance_of(d, instance)->compute(m, d, instance);
}

void friction_advance(const mjModel* m, mjData* d, int instance) {
  instance_of(d, instance)->advance(m, d, instance);
}

}  // namespace

void register_plugins() {
  static bool done = false;
  if (done) return;
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = kFrictionPluginName;
  p.capabilityflags = mjPLUGIN_PASSIVE;
  p.nattribute = sizeof(kAttributes) / sizeof(kAttributes[0]);
  p.attributes = kAttributes;
  p.nstate = +[](const mjModel*, int) { return kFrictionStateSize; };
  p.init = friction_init;
  p.destroy = friction_destroy;
  p.copy = friction_copy;
  p.reset = friction_reset;
  p.compute = friction_compute;
  p.advance = friction_advance;
  mjp_registerPlugin(&p);
  register_thread_plugin();
  done = true;
}

int find_plugin_instance(const mjModel* m, const char* plugin_name) {
  int slot = -1;
  if (mjp_getPlugin(plugin_name, &slot) == nullptr) return -1;
  for (int i = 0; i < m->nplugin; ++i) {
    if (m->plugin[i] == slot) return i;
  }
  return -1;
}

}  // namespace screwsim
