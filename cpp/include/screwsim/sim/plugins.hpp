// MuJoCo engine plugins registered by screwsim (at `import screwsim`).
//
// Plugins run inside mj_step (mj_passive), so the physics is the same whether a scene is
// stepped by the C++ runner, by mujoco.mj_step from Python, or by MuJoCo's viewer.
//
// "screwsim.friction" — regularized Coulomb friction for the tool's small-part contacts.
//   MuJoCo's own (constraint-based) friction makes a sliding, tilted blade hop: the normal
//   force swings between 0 and several N in a stick-slip cycle at any time step we tried
//   (MUJOCO-NOTES). So those contacts are frictionless in MuJoCo (condim 1) and this plugin
//   adds, at every condim-1 contact whose friction coefficient mu (MuJoCo's combined
//   contact.friction[0]) is > 0, the force on geom 2's body
//       f = -mu f_n v_t / max(|v_t|, v_eps),         v_t: tangential velocity of 2 rel. to 1
//   and -f on geom 1's body (f_n: the contact's normal force of the previous physics step,
//   stored in `advance`). The force is explicit, so near zero slip it is a viscous damper of
//   slope mu f_n / v_eps; v_eps is raised where needed to keep that damper stable on the
//   lighter body: v_eps >= n mu f_n dt w / (2 kappa), w the inverse effective mass of the
//   contact's relative motion along v_t under the implicit step, t' J (M + dt D)^-1 J' t with
//   D the dofs' damping (which implicitfast integrates implicitly: the screw's translation and
//   tilt dampers, the spin's friction slope), and n the number of friction contacts between
//   the same two bodies (their dampers add up). With M alone the 18 g screw made v_eps
//   0.2-1.4 m/s on the blade-head contact, a viscous 6 % of mu f_n at a 5 mm/s slide; with the
//   dampers it is Coulomb's 93 %.
//   Config: "velocity_eps" (m/s, default 1e-4), "stability" (kappa in (0, 1], default 0.5),
//   "tool_body" (default "screwdriver").
//   State (9): the friction wrench applied to the tool body in {w}, [f; tau about the body's
//   origin]. MuJoCo's force/torque sensors do not see forces applied as generalized forces, so
//   the F/T adapter adds this wrench to the sensor reading (see MujocoAdapter::read). Then the
//   force of the last step's contacts on the tool (N, {w}; MuJoCo's contact forces, for
//   scoring only: the true contact force is friction + this).
//
// "screwsim.thread" — the thread-interaction model (thread/model.hpp) as the screw-hole physics.
//   Attached to the screw's (free) body; {s} is the body frame, {h} the site "hole_site".
//   Every step: the model's normal wrench (explicit) is applied to the screw at {s}'s origin,
//   and the friction of the screw's turn about its own axis: the flanks' (mu "friction" on
//   sum_P N_P at the pieces' mean radius) and the bearing face's (mu "bearing_friction" on each
//   contact of the screw with a fixed body, normal forces of the previous step). Coulomb's
//   law regularized below "slip_velocity" (m/s at the contact, default 1e-6), integrated
//   implicitly through the spin dof's dof_damping (thread_plugin.cpp), so the plugin writes
//   that model field: one model must not be shared by simulations running at the same time.
//   Out of the thread model's domain (thread/model.hpp, CheckThreadPose: the screw tilted past
//   30 deg or its axis off the hole's by more than the thread's depth and clearance, or out of
//   the hole) the thread's wrench is zero: a simulation gone astray gets no NaN from it.
//   Config: pitch, major_radius, minor_radius, length, hole_major_radius, hole_minor_radius,
//   hole_depth (m), stiffness (N/m^3), friction, sections, hole_site; optional refine,
//   bearing_friction (default 0), slip_velocity (m/s).
//   State (11): [F_s_h (6): the normal wrench on the screw in {h} about {s}'s origin;
//   sum |N_P| (N); contact radius (m); the thread's friction capacity mu sum N_P r_P (N m);
//   the bearing load (N); the spin friction torque applied (N m, about {s}'s z)].
#pragma once

#include <mujoco/mujoco.h>

namespace screwsim {

inline constexpr const char* kFrictionPluginName = "screwsim.friction";
inline constexpr int kFrictionStateSize = 9;
inline constexpr const char* kThreadPluginName = "screwsim.thread";
inline constexpr int kThreadStateSize = 11;

// Register all screwsim plugins with MuJoCo (idempotent).
void register_plugins();
void register_thread_plugin();  // called by register_plugins

// Instance id of the first plugin instance of the given plugin in m, or -1.
int find_plugin_instance(const mjModel* m, const char* plugin_name);

}  // namespace screwsim
