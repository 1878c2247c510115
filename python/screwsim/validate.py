"""``screwsim validate``: the screw physics against classical screw mechanics.

Each row is one claim: a quantity, the independent reference it is checked against (a
closed-form relation from the literature, never the model itself), the model's value, the
error and whether it passes. The measurements run the real scene (``build_scene``: the
screwsim.thread plugin in MuJoCo) on a *rig*: the robot stays where it starts and a
velocity servo on the screw's spin turns the screw (a PI law whose proportional part is
implicit joint damping, so it is stable on the screw's ~6e-7 kg m^2), with an axial push
applied to the screw. Nothing here tunes a parameter.

References:

* ISO 16047 / VDI 2230 torque-tension relation, T = F (p/2pi + mu_t r2 / cos b + mu_b r_b):
  F the clamp force (the bearing load, N), p the pitch, r2 the pitch radius of the engaged
  flanks, b the flank half-angle of the thread profile (30 deg for a true ISO profile; the
  model's triangular profile of height c1 - c2 over one pitch has b = atan(p / 2 (c1 - c2))),
  r_b = (d_w + d_h) / 4 the mean bearing radius of the head's annulus (ISO 16047's D_b / 2).
  Nut factor K = T / (F d).
* mu = 0: the torque that holds an axially loaded screw is F p / 2pi exactly (virtual work).
* Self-locking: a screw under axial load F turns back by itself iff
  mu_t < tan(lambda) cos(b), tan(lambda) = p / (2 pi r2). Below it the net torque
  F (p/2pi - mu_t r2 / cos b) accelerates the screw, resisted by its inertia and the scene's
  stated viscous damping of the screw's axial motion (``SceneConfig.screw_damping``).
* VDI 2230: joint stiffness from the bolt's and the clamped parts' resilience.
* Sopwith 1948 / Yamamoto 1980: the load over the engaged turns of a bolt in tension and a
  nut (tapped part) in compression joined by the flanks, T(z) = P sinh(beta (L - z)) /
  sinh(beta L) (screwsim.reference.turn_load), against the thread model with
  ``compliance=True``: at the classical stiffness ratio (a third on the first of six turns)
  and at the scene's k, whose flanks are ~3e4 times softer than the steel bars per pitch.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from . import _validate as v

__all__ = ["Row", "rig", "free_turn", "run_validation", "format_table", "iso16047_torque",
           "vdi2230_stiffness"]


@dataclass
class Row:
    """One claim of the physics study."""

    quantity: str
    reference: str
    model: float
    expected: float
    error: float        # relative unless the row says otherwise
    tolerance: float
    unit: str = ""
    passed: bool = False

    def __post_init__(self):
        self.passed = bool(np.isfinite(self.error) and abs(self.error) <= self.tolerance)


# -- the rig ---------------------------------------------------------------------------

def _scene(screw=None, **scene):
    from screwsim.scene import SceneConfig, ToolSpec, build_scene

    kw = dict(scene)
    if screw is not None:
        kw["screw"] = screw
        # a blade that fits the slot (the robot never touches the screw on the rig)
        kw["tool"] = ToolSpec(blade_thickness=0.6 * screw.slot_width,
                              blade_width=min(10e-3, 1.5 * screw.head_radius))
    kw.setdefault("drive_angle", 0.3)
    kw.setdefault("premount_gap", 0.2e-3)
    return build_scene(SceneConfig(**kw))


def _setup(screw=None, **scene):
    """A rig scene after mj_forward: (model, data, screw body, its free joint's first dof,
    the hole's axis out of the hole in {w})."""
    import mujoco

    s = _scene(screw, **scene)
    m, d = s.model, s.data
    mujoco.mj_forward(m, d)
    axis = -d.site("hole").xmat.reshape(3, 3)[:, 2]
    return m, d, m.body("screw").id, m.joint("screw_free").dofadr[0], axis


def _spin(d, b, dof, axis) -> float:
    """The screw's angular velocity about ``axis`` (rad/s)."""
    return float(axis @ (d.xmat[b].reshape(3, 3) @ d.qvel[dof + 3:dof + 6]))


def rig(*, omega: float = 1.0, target: float | None = None, hold: bool = False,
        push: float = 5.0, snug: float = 50.0, duration: float = 300.0, screw=None,
        gain: float = 2.0, ki: float = 40.0, **scene) -> dict:
    """Turn the scene's screw with a velocity servo on its spin.

    Tightening at 1 rad/s until the bearing load exceeds ``snug`` (N), then at ``omega``
    (rad/s, > 0 tightens) until the drive torque reaches ``target`` (N m); with ``hold`` the
    servo holds the screw still (omega 0) under ``push`` (N along the hole's axis, > 0 into
    the hole) and reports the holding torque. Returns the torque, the bearing load, the
    thread's axial force, the angle turned since snug and the time.
    """
    import mujoco

    v.real("omega", omega, low=-10.0, high=10.0)
    if target is not None:
        v.real("target", target, low=0.0, low_open=True, high=40.0)
    v.real("push", push, low=0.0, high=1e4)
    v.real("snug", snug, low=0.0, high=1e4)
    v.real("duration", duration, low=0.0, low_open=True, high=3600.0)
    v.real("gain", gain, low=0.0, low_open=True, high=1e3)
    v.real("ki", ki, low=0.0, high=1e5)
    m, d, b, dof, axis = _setup(screw, **scene)
    dt = m.opt.timestep
    adr = m.plugin_stateadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, "thread")]
    d.xfrc_applied[b, :3] = -push * axis
    for _ in range(int(0.2 / dt)):
        mujoco.mj_step(m, d)
    m.dof_damping[dof + 5] = gain
    integ, snugged, turned, w = 0.0, hold, 0.0, 0.0
    t0 = d.time
    t_snug, a_snug, torques = t0, 0.0, []
    while d.time - t0 < duration:
        ramp = min(1.0, (d.time - t0) / 0.2)
        cmd = 0.0 if hold else ramp * (omega if snugged else 1.0)
        integ += ki * (cmd - w) * dt
        # the servo's torque about the screw's axis, tightening positive (clockwise seen
        # from the head: about -axis)
        d.xfrc_applied[b, 3:] = -(gain * cmd + integ) * axis
        mujoco.mj_step(m, d)
        if not np.all(np.isfinite(d.qpos)) or d.time < t0:
            return {"diverged": True}
        w = -_spin(d, b, dof, axis)
        torque = gain * (cmd - w) + integ
        turned += w * dt
        st = d.plugin_state[adr:adr + 11]
        if hold:
            torques.append(torque)
            continue
        if not snugged and st[9] > snug:
            snugged, t_snug, a_snug = True, d.time, turned
        if snugged and target is not None and turned - a_snug > 0.02 and torque >= target:
            return {"torque": torque, "bearing_load": float(st[9]), "thread_force": float(-st[2]),
                    "contact_radius": float(st[7]), "angle": turned - a_snug,
                    "time": d.time - t_snug, "speed": w}
    if hold:
        tail = np.array(torques[len(torques) // 2:])
        return {"torque": float(tail.mean()), "turned": turned}
    return {"timeout": True}


def free_turn(*, pull: float, time_s: float, **scene) -> float:
    """The angle (rad, > 0 backing off) a screw turns in ``time_s`` under an axial ``pull``
    (N, out of the hole), no tool and no drive, after settling on its flank."""
    import mujoco

    v.real("pull", pull, low=-1e4, high=1e4)
    v.real("time_s", time_s, low=0.0, low_open=True, high=60.0)
    m, d, b, dof, axis = _setup(None, **scene)
    # settle under the load with the spin held (a brake), then let go
    m.dof_damping[dof + 5] = 10.0
    n = int(0.1 / m.opt.timestep)
    for i in range(n):
        d.xfrc_applied[b, :3] = pull * axis * min(1.0, i / (0.5 * n))
        mujoco.mj_step(m, d)
    m.dof_damping[dof + 5] = 0.0
    angle = 0.0
    for _ in range(int(time_s / m.opt.timestep)):
        mujoco.mj_step(m, d)
        angle += _spin(d, b, dof, axis) * m.opt.timestep
    return angle


# -- the references --------------------------------------------------------------------

def _geometry(screw, hole_scale=1.07):
    """(kappa, r2, cos b, r_b) of the thread and head (m)."""
    kappa = screw.pitch / (2 * math.pi)
    r2 = 0.5 * (screw.major_radius + hole_scale * screw.minor_radius)
    b = math.atan(screw.pitch / (2 * (screw.major_radius - screw.minor_radius)))
    r_in = min(hole_scale * screw.major_radius, 0.95 * screw.head_radius)
    r_b = 0.5 * (screw.head_radius + r_in)
    return kappa, r2, math.cos(b), r_b


def iso16047_torque(force: float, screw, mu_t: float, mu_b: float) -> float:
    """ISO 16047: T = F (p / 2pi + mu_t r2 / cos b + mu_b r_b) (N m)."""
    kappa, r2, cb, r_b = _geometry(screw)
    return force * (kappa + mu_t * r2 / cb + mu_b * r_b)


def vdi2230_stiffness(screw, clamp_length: float | None = None) -> float:
    """Joint stiffness (N/m) of a steel bolt and plate, VDI 2230 part 1 in its simplest form:
    bolt resilience d_S = l_k / (E A) over the clamp length (shank of the nominal diameter's
    stress area), plate resilience from the substitute cone (a cylinder of outer diameter
    d_w + l_k / 10 here), k = 1 / (d_S + d_P). E = 205 GPa."""
    E = 205e9
    d = 2 * screw.major_radius
    lk = clamp_length if clamp_length is not None else d
    d3 = 2 * screw.minor_radius
    A_s = math.pi / 4 * ((d + d3) / 2) ** 2
    # bolt: the clamped shank plus the engaged thread and the head, VDI's 0.4 d and 0.5 d
    delta_s = (lk + 0.4 * d + 0.5 * d) / (E * A_s)
    dw, dh = 2 * screw.head_radius, 1.07 * d
    D_a = dw + lk / 10
    A_p = math.pi / 4 * (D_a**2 - dh**2)
    delta_p = lk / (E * A_p)
    return 1.0 / (delta_s + delta_p)


# -- the study -------------------------------------------------------------------------

def run_validation(quick: bool = False, progress=None) -> list[Row]:
    """The physics study: one :class:`Row` per claim (``quick``: fewer speeds, sizes, mu)."""
    from screwsim.scene import SceneConfig
    from screwsim.screws import ScrewSpec

    rows: list[Row] = []
    say = progress or (lambda msg: None)
    paper = ScrewSpec.paper()
    base = SceneConfig()
    kappa = paper.pitch / (2 * math.pi)
    ref = _scene(None).model  # the default scene's screw: its weight and inertia
    screw_id = ref.body("screw").id

    # mu = 0: the holding torque of an axially loaded screw is F p / 2pi
    say("mu = 0 holding torque")
    F = 50.0
    r = rig(hold=True, push=F, thread_friction=0.0, bearing_friction=0.0, duration=1.0)
    F += float(ref.body_mass[screw_id] * 9.81)  # and the screw's weight
    expected = -F * kappa  # the servo brakes: the load drives the screw in
    rows.append(Row("holding torque at mu = 0, 50 N + weight", "virtual work: T = F p / 2 pi",
                    r["torque"], expected, r["torque"] / expected - 1, 0.01, "N m"))

    # torque-tension against ISO 16047, across mu and sizes
    mus = (0.04, 0.15, 0.30) if quick else (0.04, 0.10, 0.15, 0.24, 0.30)
    sizes = ("paper",) if quick else ("paper", "M3", "M4", "M5", "M6", "M8", "M10", "M12")
    for size in sizes:
        screw = paper if size == "paper" else ScrewSpec.iso_metric(size)
        for mu in mus:
            say(f"torque-tension {size} mu {mu}")
            # a target torque for about 250 N of clamp (ISO 16047 itself picks the torque)
            target = iso16047_torque(250.0, screw, mu, mu)
            r = rig(target=target, screw=screw, thread_friction=mu, bearing_friction=mu,
                    duration=30.0)
            if "torque" not in r or not r["bearing_load"] > 0.0:  # (a diverged rig: 0 N)
                rows.append(Row(f"torque-tension {size}, mu {mu}: the rig did not reach "
                                "the torque", "ISO 16047", math.nan,
                                250.0, math.nan, 0.03, "N"))
                continue
            F_ref = r["torque"] / (iso16047_torque(1.0, screw, mu, mu))
            K = r["torque"] / (r["bearing_load"] * 2 * screw.major_radius)
            rows.append(Row(f"clamp at T = {r['torque']:.3g} N m, {size}, mu {mu} (K {K:.3f})",
                            "ISO 16047: T = F (p/2pi + mu r2/cos b + mu r_b)",
                            r["bearing_load"], F_ref, r["bearing_load"] / F_ref - 1, 0.03, "N"))

    # speed independence: clamp at the target torque over 0.01-3 rad/s
    speeds = (0.1, 1.0, 3.0) if quick else (0.01, 0.1, 0.3, 1.0, 3.0)
    target = 0.5
    clamps = []
    for w in speeds:
        say(f"speed {w} rad/s")
        clamps.append(rig(omega=w, target=target)["bearing_load"])
    spread = (max(clamps) - min(clamps)) / np.mean(clamps)
    rows.append(Row(f"clamp spread at {target} N m over {min(speeds)}-{max(speeds)} rad/s",
                    "Coulomb friction: independent of speed", float(np.mean(clamps)),
                    float(np.mean(clamps)), spread, 0.02, "N"))

    # timestep convergence: clamp and snug-to-target angle at dt and dt/2
    dts = (base.timestep, base.timestep / 2) if quick else (base.timestep, base.timestep / 2,
                                                             base.timestep / 4)
    res = []
    for dt in dts:
        say(f"timestep {dt * 1e3:g} ms")
        res.append(rig(omega=1.0, target=target, timestep=dt))
    for key, what in (("bearing_load", "clamp at 0.5 N m"), ("angle", "snug-to-target angle")):
        a, b = res[0][key], res[1][key]
        rows.append(Row(f"{what}: dt {dts[0] * 1e3:g} vs {dts[1] * 1e3:g} ms",
                        "convergence: the value at dt/2", a, b, a / b - 1, 0.02,
                        "N" if key == "bearing_load" else "rad"))

    # self-locking: above mu* = tan(lambda) cos b a loaded screw holds, below it backs off
    k2, r2, cb, _ = _geometry(paper)
    mu_star = k2 * cb / r2
    say("self-locking")
    held = free_turn(pull=100.0, time_s=1.0, thread_friction=2 * mu_star)
    rows.append(Row(f"self-locking: mu {2 * mu_star:.3f} (2 x threshold {mu_star:.4f}), "
                    "100 N, 1 s: angle", "tan(lambda) cos b: no turn (< 1e-3 rad)",
                    held, 0.0, held / 1e-3, 1.0, "rad"))
    mu_lo, t_lo, pull = 0.5 * mu_star, 0.02, 2.0
    I_eff = ref.body_inertia[screw_id][2] + ref.body_mass[screw_id] * k2**2
    c = base.screw_damping * k2**2
    T_net = pull * (k2 - mu_lo * r2 / cb)
    tau = I_eff / c
    w_inf = T_net / c
    predicted = w_inf * (t_lo - tau * (1 - math.exp(-t_lo / tau)))
    backed = free_turn(pull=pull, time_s=t_lo, thread_friction=mu_lo)
    rows.append(Row(f"self-locking: mu {mu_lo:.4f} (half the threshold), {pull:g} N, "
                    f"{t_lo * 1e3:g} ms: backs off", "Coulomb: I th'' = F (p/2pi - mu r2/cos b) "
                    "- c kappa^2 th'", backed, predicted, backed / predicted - 1, 0.05, "rad"))

    # advance per revolution under 5 N
    say("advance per revolution")
    adv = _advance_per_rev()
    rows.append(Row("advance per revolution under 5 N", "the pitch", adv, paper.pitch,
                    adv / paper.pitch - 1, 0.01, "m"))

    # joint stiffness: the clamp's slope against the angle, over the lead, vs VDI 2230
    a, b = res[0], rig(omega=1.0, target=0.25)
    k_model = (a["bearing_load"] - b["bearing_load"]) / ((a["angle"] - b["angle"]) * kappa)
    k_vdi = vdi2230_stiffness(paper)
    rows.append(Row("joint stiffness (clamp slope / lead)", "VDI 2230 bolt + plate resilience",
                    k_model, k_vdi, k_model / k_vdi - 1, 0.5, "N/m"))

    # the load over six engaged turns: the thread model alone (no simulation), a steel plate
    # six pitches thick with the screw through it, pulled 10 um past the free play
    say("load over the engaged turns")
    rows.extend(turn_load_rows(base.thread_stiffness, base.thread_sections))
    return rows


def turn_load_rows(scene_stiffness: float, sections: int) -> list[Row]:
    """The first engaged turn's share of six turns against Sopwith's series-spring solution
    (screwsim.reference.turn_load), at the classical stiffness ratio and at the scene's k."""
    from screwsim import ThreadGeometry, ThreadModel
    from screwsim.reference import turn_load as tl

    turns = 6
    g = ThreadGeometry.paper()
    hole = g.tapped_hole(depth=turns * g.pitch)
    per_k = tl.turn_stiffness(stiffness=1.0, major_radius=g.major_radius,
                              hole_minor_radius=hole.minor_radius, flank_angle=g.flank_angle)
    probe = ThreadModel(g, hole, compliance=True)
    c = tl.series_compliance(modulus=probe.elastic_modulus, major_radius=g.major_radius,
                             minor_radius=g.minor_radius, hole_major_radius=hole.major_radius,
                             hole_minor_radius=hole.minor_radius,
                             part_outer_radius=probe.part_outer_radius)
    k_classical = tl.CLASSICAL_RATIO / (c * g.pitch) / per_k
    rows = []
    for k, what in ((k_classical, f"classical ratio K_t c p = {tl.CLASSICAL_RATIO}"),
                    (scene_stiffness, "the scene's k")):
        m = ThreadModel(g, hole, compliance=True, stiffness=k, sections=sections, refine=1)
        loads = m.turn_loads(m.centred_pose(10.0, axial_offset=-(m.axial_free_play + 10e-6)))
        share = float(loads[0] / loads.sum())
        want = float(tl.turn_shares(turns=turns, pitch=g.pitch, turn_stiffness=k * per_k,
                                    compliance=c)[0])
        rows.append(Row(f"first engaged turn's share of {turns}, steel, {what} (k {k:.2g})",
                        "Sopwith 1948 series springs: T ~ sinh(beta (L - z))",
                        share, want, share / want - 1, 0.05, ""))
    return rows


def _advance_per_rev() -> float:
    import mujoco

    m, d, b, dof, axis = _setup(None, premount_gap=3e-3)
    dt = m.opt.timestep
    d.xfrc_applied[b, :3] = -5.0 * axis
    for _ in range(int(0.3 / dt)):
        mujoco.mj_step(m, d)
    m.dof_damping[dof + 5] = 0.05
    d.xfrc_applied[b, 3:] = -0.05 * 1.0 * axis
    z0, turned = float(d.xpos[b] @ axis), 0.0
    while turned < 2 * math.pi and d.time < 30:
        mujoco.mj_step(m, d)
        turned += -_spin(d, b, dof, axis) * dt
    return (z0 - float(d.xpos[b] @ axis)) / (turned / (2 * math.pi))


def format_table(rows: list[Row]) -> str:
    head = f"{'quantity':<68} {'model':>11} {'reference':>11} {'error':>8}  pass  reference"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r.quantity:<68} {r.model:>11.4g} {r.expected:>11.4g} "
                     f"{r.error:>+8.2%}  {'yes ' if r.passed else 'FAIL'}  {r.reference}")
    return "\n".join(lines)


def write_json(rows: list[Row], path: Path, *, quick: bool, wall_s: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"quick": quick, "wall_s": round(wall_s, 1),
                                "rows": [asdict(r) for r in rows]}, indent=1) + "\n")


def main(quick: bool = False, out: Path | None = None) -> int:
    t0 = time.perf_counter()
    rows = run_validation(quick=quick, progress=lambda msg: print(f"  {msg}", flush=True))
    print(format_table(rows))
    if out is not None:
        write_json(rows, out, quick=quick, wall_s=time.perf_counter() - t0)
    return 0 if all(r.passed for r in rows) else 1
