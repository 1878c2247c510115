"""Plots of trials and phase logs (matplotlib: each function returns a Figure; the backend is
matplotlib's choice, inline in Jupyter, Agg without a display, and the CLI forces Agg)."""

from __future__ import annotations

import matplotlib.pyplot as plt

from .sim import PhaseLog


def _check_result(result) -> None:
    from .trial import TrialResult

    if not isinstance(result, TrialResult):
        raise TypeError(f"result must be a TrialResult (from run_trial), got "
                        f"{type(result).__name__}")


def plot_wrench(log: PhaseLog, *, title: str = "", frame: str = "sensor"):
    """Force and torque of the gravity-compensated F/T wrench against time.

    Args:
        log: a phase log.
        title: figure title.
        frame: ``"sensor"`` (rho_a in {a}) or ``"world"`` ({w}, torque about the control point).

    Returns:
        The matplotlib Figure.
    """
    if not isinstance(log, PhaseLog):
        raise TypeError(f"log must be a PhaseLog (a PhaseResult's .log), got "
                        f"{type(log).__name__}")
    if frame not in ("sensor", "world"):
        raise ValueError(f"frame must be 'sensor' or 'world', got {frame!r}")
    W = log.F_ext_A if frame == "sensor" else log.F_ext_P_W
    fig, (ax_f, ax_t) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    for i, c in enumerate("xyz"):
        ax_f.plot(log.time, W[:, i], label=f"f{c}")
        ax_t.plot(log.time, W[:, 3 + i], label=f"tau{c}")
    ax_f.set_ylabel("force (N)")
    ax_t.set_ylabel("torque (N m)")
    ax_t.set_xlabel("time (s)")
    for ax in (ax_f, ax_t):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", ncol=3, fontsize=8)
    ax_f.set_title(title or f"external wrench on the tool ({frame} frame)")
    fig.tight_layout()
    return fig


# phase colours for shading (cycled)
_PHASE_COLORS = ["#e8f0fe", "#fde8e8", "#e8fde9", "#fdf6e3", "#efe8fd", "#e3f7fd", "#f5f5f5"]


def shade_phases(ax, phases, *, label_min_width: float = 0.4):
    """Shade the phases of a trial on a time axis, labelling the wide ones."""
    names = []
    for ph in phases:
        if ph.name not in names:
            names.append(ph.name)
    for ph in phases:
        c = _PHASE_COLORS[names.index(ph.name) % len(_PHASE_COLORS)]
        ax.axvspan(ph.t_start, ph.t_end, color=c, lw=0, zorder=0)
        if ph.t_end - ph.t_start >= label_min_width:
            ax.text(0.5 * (ph.t_start + ph.t_end), 0.98, ph.name,
                    transform=ax.get_xaxis_transform(), ha="center", va="top", fontsize=6,
                    rotation=90, clip_on=True, color="0.35")


def plot_mount(result, *, title: str | None = None):
    """A mounting trial in the spirit of the paper's Fig. 6-7: the contact force on the tool
    (in {w}) against time with the phases shaded, and the tip point's path over the head seen
    from above, in the screw's frame, with the head and the slot drawn.

    Args:
        result: a :class:`~screwsim.TrialResult` of task ``"mount"`` (or any task recording
            the same signals).
    Returns:
        The matplotlib Figure.
    """
    import numpy as np

    from .trial import _true_screw_pose

    _check_result(result)
    sig = result.signals
    if "wrench" not in sig or "tip" not in sig:
        raise ValueError("result must carry 'wrench' and 'tip' signals (a mount trial)")
    fig = plt.figure(figsize=(12, 5.2))
    ax = fig.add_axes([0.06, 0.12, 0.52, 0.72])
    t = sig["time"]
    W = sig["wrench"]
    for i, (c, col) in enumerate(zip("xyz", ["tab:red", "tab:green", "tab:blue"])):
        ax.plot(t, W[:, i], color=col, lw=0.8, label=f"f{c}")
    shade_phases(ax, result.phases)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force on the tool, {w} (N)")
    ax.set_ylim(-3, 6)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, ncol=3)
    # tip path over the head, in the screw frame at the start
    ax2 = fig.add_axes([0.64, 0.12, 0.34, 0.72])
    R, p = _true_screw_pose(sig, 0)
    from .scene import SceneConfig  # noqa: F401  (geometry comes with the result's metrics)

    rel = (sig["tip"] - p) @ R
    head_r = result.metrics.get("head_radius_m", 8e-3)
    slot_w = result.metrics.get("slot_width_m", 2e-3)
    a = np.linspace(0, 2 * np.pi, 200)
    ax2.plot(head_r * 1e3 * np.cos(a), head_r * 1e3 * np.sin(a), "k-", lw=1)
    L = np.sqrt(head_r**2 - (slot_w / 2) ** 2) * 1e3
    ax2.fill_between([-L, L], [-slot_w / 2 * 1e3] * 2, [slot_w / 2 * 1e3] * 2, color="0.8",
                     label="slot")
    head_top = result.metrics.get("head_top_in_s_m", rel[:, 2].min())
    below = rel[:, 2] < head_top + 0.3e-3  # the tip point on or in the head (not in the air)
    ax2.plot(rel[below, 0] * 1e3, rel[below, 1] * 1e3, "-", color="tab:purple", lw=1,
             label="tip point (in contact)")
    ax2.plot(rel[0, 0] * 1e3, rel[0, 1] * 1e3, "o", color="tab:orange", label="start")
    ax2.set_aspect("equal")
    ax2.set_xlim(-1.3 * head_r * 1e3, 1.3 * head_r * 1e3)
    ax2.set_ylim(-1.3 * head_r * 1e3, 1.3 * head_r * 1e3)
    ax2.set_xlabel("x of {s} (mm, along the slot)")
    ax2.set_ylabel("y of {s} (mm)")
    ax2.legend(loc="upper right", fontsize=7)
    ax2.grid(True, alpha=0.3)
    m = result.metrics
    fig.suptitle(title or (f"mount, seed {result.seed}: "
                           f"{'inserted' if m.get('inserted') else 'failed: ' + str(result.failure)}"
                           f", {m.get('mount_time_s', 0):.1f} s, found at {m.get('found_at', '?')}"),
                 fontsize=10)
    return fig


def plot_drive(result, *, title: str | None = None):
    """A driving trial in the spirit of the paper's Fig. 8: the axial torque against the angle
    turned with the snug point (the head seated) marked; and the axial and tangential forces
    on the tool against time with the torquing strokes shaded.

    Args:
        result: a :class:`~screwsim.TrialResult` of task ``"drive"`` or ``"fasten"``.
    Returns:
        The matplotlib Figure.
    """
    import numpy as np

    _check_result(result)
    sig = result.signals
    if "torque_angle" not in sig or "wrench" not in sig:
        raise ValueError("result must carry 'torque_angle' and 'wrench' signals (a drive or "
                         "fasten trial)")
    m = result.metrics
    fig = plt.figure(figsize=(12, 7.5))
    # torque against angle
    ax = fig.add_axes([0.07, 0.58, 0.40, 0.34])
    ta = np.asarray(sig["torque_angle"]).reshape(-1, 2)
    if len(ta):
        ax.plot(ta[:, 0] / (2 * np.pi), ta[:, 1] * 1e3, ".", ms=1.5, color="tab:blue",
                label="axial torque (engaged)")
    snug = m.get("snug_angle_rad", float("nan"))
    if np.isfinite(snug) and len(ta):
        tq = float(np.interp(snug, ta[:, 0], ta[:, 1]))
        ax.plot([snug / (2 * np.pi)], [tq * 1e3], "o", color="tab:red", ms=7,
                label=f"snug: head seated ({snug / (2 * np.pi):.2f} turns)")
    if m.get("seated"):
        ax.axhline(m.get("final_torque_nm", 0.0) * 1e3, color="tab:green", lw=0.8, ls="--",
                   label=f"final {m.get('final_torque_nm', 0.0):.3f} N m")
    ax.set_xlabel("angle turned by the tool (turns)")
    ax.set_ylabel("axial torque (mN m)")
    ax.set_yscale("symlog", linthresh=5.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    # torque against angle, zoomed on the run-down (before snug)
    ax3 = fig.add_axes([0.56, 0.58, 0.40, 0.34])
    if len(ta):
        keep = ta[:, 0] < (snug if np.isfinite(snug) else np.inf)
        ax3.plot(ta[keep, 0] / (2 * np.pi), ta[keep, 1] * 1e3, ".", ms=1.5, color="tab:blue")
    ax3.set_xlabel("angle turned (turns)")
    ax3.set_ylabel("axial torque (mN m)")
    ax3.set_title("run-down (thread friction only)", fontsize=9)
    ax3.grid(True, alpha=0.3)
    # forces against time
    t, W = sig["time"], sig["wrench"]
    axf = fig.add_axes([0.07, 0.08, 0.89, 0.38])
    axf.plot(t, W[:, 2], color="tab:blue", lw=0.8, label="axial (z)")
    axf.plot(t, W[:, 0], color="tab:red", lw=0.8, label="tangential x")
    axf.plot(t, W[:, 1], color="tab:green", lw=0.8, label="tangential y")
    for ph in result.phases:
        if ph.name in ("stroke", "tighten", "locate"):
            axf.axvspan(ph.t_start, ph.t_end, color="#fdf6e3" if ph.name != "tighten"
                        else "#e8fde9", lw=0, zorder=0)
    axf.set_xlabel("time (s); strokes shaded (tightening in green)")
    axf.set_ylabel("force on the tool, {w} (N)")
    axf.set_ylim(-2, 8)
    axf.grid(True, alpha=0.3)
    axf.legend(loc="upper left", fontsize=8, ncol=3)
    fig.suptitle(title or (
        f"{result.task}, seed {result.seed}: "
        + ("seated" if m.get("seated") else
           (f"{m.get('iterations', 0)} iterations" if result.success
            else f"failed: {result.failure}"))
        + f", {m.get('strokes', 0)} strokes, mean iteration "
        f"{m.get('mean_iteration_time_s', float('nan')):.2f} s"), fontsize=10)
    return fig
