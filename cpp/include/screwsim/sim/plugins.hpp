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
//   contact's relative motion along v_t and n the number of friction contacts between the
//   same two bodies (their dampers add up).
//   Config: "velocity_eps" (m/s, default 1e-4), "stability" (kappa in (0, 1], default 0.5),
//   "tool_body" (default "screwdriver").
//   State (6): the friction wrench applied to the tool body in {w}, [f; tau about the body's
//   origin]. MuJoCo's force/torque sensors do not see forces applied as generalized forces, so
//   the F/T adapter adds this wrench to the sensor reading (see MujocoAdapter::read).
//
// "screwsim.thread" — the thread-interaction model (thread/model.hpp) as the screw-hole physics.
//   Attached to the screw's (free) body; {s} is the body frame, {h} the site "hole_site".
//   Every step: the model's normal wrench (explicit) is applied to the screw at {s}'s origin.
//   Thread friction is MuJoCo dry friction (an implicit constraint, so a screw that is not
//   driven sticks instead of creeping) on the screw's rotation about its own axis, with the
//   capacity mu * sum_P |N_P| r_P of this step's contact (N_P the pieces' normal forces, r_P
//   their distances from the axis): the plugin writes it to dof_frictionloss, so one model
//   must not be shared by simulations running at the same time. Explicit friction cannot be
//   used here: below the slip speed it is a viscous term ~0.2 N m s/rad on a screw of
//   ~6e-7 kg m^2, stable only for steps below ~5 us.
//   Config: pitch, major_radius, minor_radius, length, hole_major_radius, hole_minor_radius,
//   hole_depth (m), stiffness (N/m^3), friction, sections, hole_site.
//   State (9): [F_s_h (6): the normal wrench on the screw in {h} about {s}'s origin;
//   sum |N_P| (N); contact radius (m); friction capacity (N m)].
#pragma once

#include <mujoco/mujoco.h>

namespace screwsim {

inline constexpr const char* kFrictionPluginName = "screwsim.friction";
inline constexpr int kFrictionStateSize = 6;
inline constexpr const char* kThreadPluginName = "screwsim.thread";
inline constexpr int kThreadStateSize = 9;

// Register all screwsim plugins with MuJoCo (idempotent).
void register_plugins();
void register_thread_plugin();  // called by register_plugins

// Instance id of the first plugin instance of the given plugin in m, or -1.
int find_plugin_instance(const mjModel* m, const char* plugin_name);

}  // namespace screwsim
