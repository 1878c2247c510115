"""Plots of phase logs (matplotlib, Agg backend: works without a display)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .sim import PhaseLog  # noqa: E402


def plot_wrench(log: PhaseLog, *, title: str = "", frame: str = "sensor"):
    """Force and torque of the gravity-compensated F/T wrench against time.

    Args:
        log: a phase log.
        title: figure title.
        frame: ``"sensor"`` (rho_a in {a}) or ``"world"`` ({w}, torque about the control point).

    Returns:
        The matplotlib Figure.
    """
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
