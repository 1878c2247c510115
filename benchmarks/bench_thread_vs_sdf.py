"""Our thread model against MuJoCo's own SDF nut and bolt plugins (prints, never asserts).

    python benchmarks/bench_thread_vs_sdf.py [--quick]

The SDF plugins ``mujoco.sdf.nut`` / ``mujoco.sdf.bolt`` (shipped in the wheel's plugin folder,
loaded with ``import mujoco``) have a fixed thread: pitch 1/12 m, 45 deg flanks, depth 1/24 m
on a radius attribute. Both set-ups use that size: a fixed bolt (radius 0.255 m, threaded down
to its head 0.5 m below the tip) and a nut (radius 0.26 m, 0.5 m thick, the SDF nut's mass
and inertia: 462 kg) that starts two turns on the bolt.

- SDF: the plugins' signed distance fields collide through MuJoCo's contact solver.
- ours: the nut is a geometry-free body; the thread wrench is computed from its pose and
  twist by screwsim.ThreadModel in a Python mjcb_passive callback (mj_applyFT on
  qfrc_passive). Its stiffness k is set so that the axial stiffness gives the same natural
  frequency as the SDF contacts' soft constraint (solref time constant 10 ms: ~100 rad/s).

Experiments, each at a ladder of time steps:
  A. drive: the same torque (50 N m) turns the free nut (free-joint damping 30 as in MuJoCo's
     nutbolt.xml, gravity off); simulated seconds per wall second, advance per revolution
     against the pitch, and stability;
  B. torque-tension: the nut on a hinge + slide along the bolt, turned at 0.5 rad/s by a
     velocity servo against an axial load F (pushing it off the bolt); the servo torque
     against F, tightening and loosening, against the power-screw relation.
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco
import numpy as np
from screwsim import ThreadGeometry, ThreadModel

PITCH = 1.0 / 12.0  # m, hard-wired in the SDF plugins
DEPTH = 0.5 / 12.0  # m, radial depth of their triangle wave
BOLT_R, NUT_R = 0.255, 0.26
MU = 0.01  # friction of MuJoCo's nutbolt.xml
TORQUE = 50.0  # N m
DAMPING = 30.0  # free-joint damping in nutbolt.xml
TIP_Z = 1.0  # world height of the bolt's tip; threads down to its head at 0.5
NUT_Z0 = TIP_Z - 2 * PITCH  # the nut's entry face starts two turns down the bolt


def _sdf_xml(dt: float, joints: str, actuator: str) -> str:
    return f"""
<mujoco>
  <extension>
    <plugin plugin="mujoco.sdf.nut"><instance name="nut"><config key="radius" value="{NUT_R}"/></instance></plugin>
    <plugin plugin="mujoco.sdf.bolt"><instance name="bolt"><config key="radius" value="{BOLT_R}"/></instance></plugin>
  </extension>
  <compiler autolimits="true"/>
  <asset><mesh name="nut"><plugin instance="nut"/></mesh><mesh name="bolt"><plugin instance="bolt"/></mesh></asset>
  <option sdf_iterations="10" sdf_initpoints="40" timestep="{dt}" gravity="0 0 0" integrator="implicitfast"/>
  <default><geom solref="0.01 1" solimp=".95 .99 .0001" friction="{MU}"/></default>
  <worldbody>
    <body name="nut" pos="0 0 {NUT_Z0}" quat="0 1 0 0">{joints}
      <geom type="sdf" name="nut" mesh="nut"><plugin instance="nut"/></geom>
    </body>
    <body euler="180 0 0"><geom type="sdf" name="bolt" mesh="bolt"><plugin instance="bolt"/></geom></body>
  </worldbody>
  <actuator>{actuator}</actuator>
</mujoco>"""


def _ours_xml(dt: float, joints: str, actuator: str, mass: float, inertia) -> str:
    # the nut's body frame is the hole frame {h}: entry face, z up into the nut
    ix, iy, iz = inertia
    return f"""
<mujoco>
  <option timestep="{dt}" gravity="0 0 0" integrator="implicitfast"/>
  <worldbody>
    <body name="nut" pos="0 0 {NUT_Z0}">{joints}
      <inertial pos="0 0 0" mass="{mass}" diaginertia="{ix} {iy} {iz}"/>
    </body>
  </worldbody>
  <actuator>{actuator}</actuator>
</mujoco>"""


FREE = f'<joint name="free" type="free" damping="{DAMPING}"/>'


def _hinge_slide(sdf: bool) -> str:
    # axes in the nut's body frame; the SDF nut's frame is flipped (its z points down)
    a = "0 0 -1" if sdf else "0 0 1"
    return (
        f'<joint name="slide" type="slide" axis="{a}"/>'
        f'<joint name="hinge" type="hinge" axis="{a}"/>'
    )


SERVO = '<velocity name="servo" joint="hinge" kv="2000"/>'


class OurThread:
    """The thread model acting on the nut body through mjcb_passive."""

    def __init__(self, stiffness: float, damping: float = 0.0):
        self.screw = ThreadGeometry(
            pitch=PITCH,
            major_radius=BOLT_R + DEPTH,
            minor_radius=BOLT_R,
            length=TIP_Z - 0.5,
            name="SDF-size bolt",
        )
        hole = ThreadGeometry(
            pitch=PITCH,
            major_radius=NUT_R + DEPTH,
            minor_radius=NUT_R,
            length=0.5,
            name="SDF-size nut",
        )
        self.model = ThreadModel(
            self.screw, hole, stiffness=stiffness, friction=MU, damping=damping
        )
        # the bolt's frame {s}: at its tip, z towards its head (world -z)
        self.R_ws = np.diag([1.0, -1.0, -1.0])
        self.p_ws = np.array([0.0, 0.0, TIP_Z])
        self.calls = 0
        self.seconds = 0.0

    def __call__(self, m, d):
        t0 = time.perf_counter()
        nut = 1
        R_wh = d.xmat[nut].reshape(3, 3)
        p_wh = d.xpos[nut]
        X_hs = np.eye(4)
        X_hs[:3, :3] = R_wh.T @ self.R_ws
        X_hs[:3, 3] = R_wh.T @ (self.p_ws - p_wh)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, nut, vel, 0)
        w_w, v_w = vel[:3], vel[3:]  # of the nut, at its frame origin, in world
        # twist of {s} (fixed) relative to {h} (the nut), at So, in {h}
        v_rel = -(v_w + np.cross(w_w, self.p_ws - p_wh))
        V_hs = np.concatenate([R_wh.T @ v_rel, R_wh.T @ (-w_w)])
        w = self.model.wrench(X_hs, V_hs)  # on the bolt; the nut gets the opposite
        mujoco.mj_applyFT(m, d, R_wh @ -w[:3], R_wh @ -w[3:], self.p_ws, nut, d.qfrc_passive)
        self.calls += 1
        self.seconds += time.perf_counter() - t0


def nut_mass_inertia():
    m = mujoco.MjModel.from_xml_string(_sdf_xml(0.002, FREE, ""))
    b = m.body("nut").id
    return float(m.body_mass[b]), m.body_inertia[b].copy()


def calibrate_stiffness(mass: float, omega: float = 100.0, load: float = 200.0) -> float:
    """k such that the axial tangent stiffness at ``load`` N, 2 turns engaged, is m omega^2."""
    target = mass * omega**2
    lo, hi = 1e5, 1e10
    for _ in range(40):
        k = math.sqrt(lo * hi)
        t = OurThread(k).model.axial_stiffness([load], turns=2.0).tangent[0]
        lo, hi = (k, hi) if t < target else (lo, k)
    return math.sqrt(lo * hi)


def _world_yaw_rate(m, d, sdf: bool) -> float:
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, 1, vel, 0)
    return vel[2]


def drive(
    kind: str, dt: float, duration: float, stiffness: float, damping: float, mass: float, inertia
):
    """Experiment A. Returns (sim s per wall s, advance per rev / pitch, stable)."""
    if kind == "sdf":
        m = mujoco.MjModel.from_xml_string(_sdf_xml(dt, FREE, ""))
    else:
        m = mujoco.MjModel.from_xml_string(_ours_xml(dt, FREE, "", mass, inertia))
        mujoco.set_mjcb_passive(OurThread(stiffness, damping))
    d = mujoco.MjData(m)
    nut = m.body("nut").id
    d.xfrc_applied[nut] = [0, 0, 0, 0, 0, -TORQUE]  # world -z: tightening (right-hand thread)
    mujoco.mj_forward(m, d)
    z_start = d.xpos[nut][2]
    angle, w_max, ok = 0.0, 0.0, True
    trace = []
    vel = np.zeros(6)
    t0 = time.perf_counter()
    try:
        while d.time < duration:
            mujoco.mj_step(m, d)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, nut, vel, 0)
            angle += vel[2] * dt
            w_max = max(w_max, float(np.abs(vel[:3]).max()))
            if d.time >= duration / 3:
                trace.append((angle, d.xpos[nut][2]))
            if not np.all(np.isfinite(d.qvel)) or not 0.45 < d.xpos[nut][2] < 2.0:
                ok = False
                break
    finally:
        wall = time.perf_counter() - t0
        mujoco.set_mjcb_passive(None)
    if not ok or len(trace) < 10:
        return d.time / wall, math.nan, False
    a, z = np.array(trace).T
    per_rev = np.polyfit(-a / (2 * math.pi), -z, 1)[0] / PITCH  # advance (down) per turn
    lateral = float(np.hypot(*d.xpos[nut][:2]))
    # stable: no blow-up, no wobble, it screws on (the advance itself is reported, not judged)
    stable = bool(w_max < 3 * TORQUE / DAMPING and lateral < 0.01 and z_start > d.xpos[nut][2])
    return d.time / wall, per_rev, stable


def torque_vs_load(
    kind: str,
    dt: float,
    loads,
    stiffness: float,
    damping: float,
    mass: float,
    inertia,
    omega: float,
    duration: float = 4.0,
):
    """Experiment B: mean servo torque about world -z (N m) over the last half, turning at
    omega about world -z (> 0 tightens), the load pushing the nut up, off the bolt."""
    out = []
    for load in loads:
        if kind == "sdf":
            m = mujoco.MjModel.from_xml_string(_sdf_xml(dt, _hinge_slide(True), SERVO))
        else:
            m = mujoco.MjModel.from_xml_string(
                _ours_xml(dt, _hinge_slide(False), SERVO, mass, inertia)
            )
            mujoco.set_mjcb_passive(OurThread(stiffness, damping))
        d = mujoco.MjData(m)
        nut = m.body("nut").id
        d.ctrl[0] = -omega  # both hinges turn about world +z
        d.xfrc_applied[nut] = [0, 0, load, 0, 0, 0]
        samples = []
        try:
            while d.time < duration:
                mujoco.mj_step(m, d)
                if d.time > duration / 2:
                    samples.append(-d.actuator_force[0])
        finally:
            mujoco.set_mjcb_passive(None)
        out.append(float(np.mean(samples)) if np.all(np.isfinite(samples)) else math.nan)
    return np.array(out)


def power_screw(load: float, mu: float, r: float, raising: bool) -> float:
    """Torque to turn a nut against (raising) or with (lowering) an axial load, 45 deg flanks."""
    tl = PITCH / (2 * math.pi * r)
    sec = 1 / math.cos(math.pi / 4)
    if raising:
        return load * r * (tl + mu * sec) / (1 - mu * tl * sec)
    # the load overhauls the nut: the servo brakes it, in the tightening direction
    return load * r * (tl - mu * sec) / (1 + mu * tl * sec)


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    duration = 4.0 if args.quick else 8.0
    mass, inertia = nut_mass_inertia()
    k = calibrate_stiffness(mass)
    print(
        f"mujoco {mujoco.__version__}; nut {mass:.1f} kg, inertia {np.round(inertia, 2)} kg m^2; "
        f"pitch {PITCH * 1e3:.1f} mm, mu {MU}"
    )
    # Hunt-Crossley d giving critical damping (as the SDF contacts' solref damping ratio 1) at
    # the calibration point: d F n_z = 2 sqrt(k_t m)
    damp = 2 * mass * 100.0 / (200.0 * math.cos(math.pi / 4))
    print(
        f"our stiffness k = {k:.3g} N/m^3 (axial natural frequency 100 rad/s at 200 N, "
        f"2 turns); damped variant d = {damp:.0f} s/m (critical there)"
    )
    cb = OurThread(k)
    X = cb.model.centred_pose(2.0, axial_offset=cb.model.axial_free_play + 1e-3)
    V = np.array([0, 0, 0.02, 0, 0, 1.5])
    t0 = time.perf_counter()
    for _ in range(5000):
        cb.model.wrench(X, V)
    us = (time.perf_counter() - t0) / 5000 * 1e6
    print(
        f"our wrench at this size (2 turns engaged, {cb.model.sections} sections): {us:.1f} us "
        "per call from Python"
    )

    print(f"\n== A. drive by {TORQUE:.0f} N m, {duration:.0f} s simulated ==")
    print(
        "rt = simulated s per wall s; adv/rev = advance per revolution / pitch (fit over the "
        "last 2/3)"
    )
    variants = (("sdf", 0.0), ("ours", 0.0), ("ours", damp))
    names = ("SDF", "ours", "ours damped")
    print(f"{'dt ms':>6} | " + " | ".join(f"{n:>11} rt {'adv/rev':>7} {'ok':>5}" for n in names))
    best = {n: None for n in names}
    for dt in (0.5e-3, 1e-3, 2e-3, 5e-3, 10e-3, 20e-3, 40e-3):
        cols = []
        for name, (kind, dmp) in zip(names, variants):
            rt, per_rev, stable = drive(kind, dt, duration, k, dmp, mass, inertia)
            cols.append(f"{rt:14.1f} {per_rev:7.4f} {stable!s:>5}")
            if stable:
                best[name] = (dt, rt, per_rev)
        print(f"{dt * 1e3:6.1f} | " + " | ".join(cols))
    for name, b in best.items():
        if b:
            print(
                f"{name:>11}: largest stable dt {b[0] * 1e3:.1f} ms: {b[1]:.1f} simulated s per "
                f"wall s, advance per revolution {b[2]:.4f} pitch"
            )
        else:
            print(f"{name:>11}: no stable time step in the ladder")
    print(
        "(ours calls the thread model from a Python mjcb_passive callback: most of its wall time\n"
        " is Python; a native passive plugin removes that)"
    )

    loads = np.array([0.0, 100.0, 200.0, 400.0, 800.0])
    print("\n== B. turning torque against an axial load F pushing the nut off the bolt ==")
    print(
        "velocity servo at 0.5 rad/s, dt 2 ms; tightening = turning the nut onto the bolt, "
        "against F; loosening: F overhauls the nut, the servo brakes it"
    )
    model = OurThread(k).model
    r_m = model.wrench_details(
        model.centred_pose(2.0, axial_offset=-(model.axial_free_play + 1e-3))
    ).contact_radius
    for omega, name, raising in ((0.5, "tightening", True), (-0.5, "loosening", False)):
        t_sdf = torque_vs_load("sdf", 2e-3, loads, k, 0.0, mass, inertia, omega)
        t_ours = torque_vs_load("ours", 2e-3, loads, k, damp, mass, inertia, omega)
        ref = np.array([power_screw(F, MU, r_m, raising) for F in loads])
        print(f"-- {name} --")
        print(f"{'load N':>7} {'SDF N m':>9} {'ours N m':>9} {'power screw':>12}")
        for F, a, b, c in zip(loads, t_sdf, t_ours, ref):
            print(f"{F:7.0f} {a:9.2f} {b:9.2f} {c:12.2f}")
        slope = lambda t: np.polyfit(loads, t, 1)[0] * 1e3
        print(
            f"dT/dF (mm): SDF {slope(t_sdf):.2f}, ours {slope(t_ours):.2f}, power screw "
            f"{slope(ref):.2f} (r_m = {r_m:.3f} m; frictionless p/2pi = "
            f"{PITCH / (2 * math.pi) * 1e3:.2f})"
        )
        grows = lambda t: bool(np.all(np.diff(t) > 0))
        print(f"torque grows with the load: SDF {grows(t_sdf)}, ours {grows(t_ours)}")


if __name__ == "__main__":
    main()
