"""NumPy reference: the load over the engaged turns of a bolt-nut series-spring model.

The classical continuous solution (Sopwith 1948, "The distribution of load in screw threads",
Proc. IMechE 159; the same model as Yamamoto 1980's series springs, without his tooth-
deflection terms): the screw's core (axial compliance 1 / (E A_s) per unit length) in
tension and the tapped part (1 / (E A_n)) in compression, joined along the engagement
0 <= z <= L (z the depth below the loaded face) by flanks of axial stiffness k_l per unit
length. The relative shift u(z) obeys u'' = c k_l (delta - u) with c = 1/(E A_s) + 1/(E A_n),
u(0) = 0 and no force past L, so the load beyond depth z is

    T(z) = P sinh(beta (L - z)) / sinh(beta L),   beta^2 = c k_l,

and turn t (depth [t p, (t + 1) p)) carries (T(t p) - T((t + 1) p)) / P of the load P.

The stiffness inputs from the geometry (what the C++ model's thread/compliance.hpp states):
a flank strip of a concentric screw pushed delta along the axis has the area Dr delta,
Dr = c1 - c2_h, on a ring of mean radius (c1 + c2_h) / 2, and its normal force k V has the
axial part cos(alpha) of it: K_t = k 2 pi r_m Dr cos(alpha) per turn, k_l = K_t / p.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["turn_stiffness", "series_compliance", "turn_shares", "CLASSICAL_RATIO"]

CLASSICAL_RATIO = 0.16
"""K_t c p of a steel bolt-nut pair for which the continuous model gives the first of six
turns the classical third of the load (Sopwith's and Yamamoto's analyses; the often quoted
34 / 23 / 16 / 11 / 9 / 7 %)."""


def turn_stiffness(*, stiffness: float, major_radius: float, hole_minor_radius: float,
                   flank_angle: float) -> float:
    """K_t (N/m): the flanks' axial stiffness per turn of a concentric screw."""
    dr = major_radius - hole_minor_radius
    r_m = 0.5 * (major_radius + hole_minor_radius)
    return stiffness * 2.0 * math.pi * r_m * dr * math.cos(flank_angle)


def series_compliance(*, modulus: float, major_radius: float, minor_radius: float,
                      hole_major_radius: float, hole_minor_radius: float,
                      part_outer_radius: float) -> float:
    """c = 1/(E A_s) + 1/(E A_n) (1/N): A_s = pi/4 ((d2 + d3)/2)^2 (ISO 898-1's stress area,
    d2 = c1 + c2, d3 = 2 c2), A_n = pi (R_o^2 - r_2h^2), r_2h the hole's pitch radius."""
    d2, d3 = major_radius + minor_radius, 2.0 * minor_radius
    a_s = math.pi / 4 * ((d2 + d3) / 2) ** 2
    r2h = 0.5 * (hole_major_radius + hole_minor_radius)
    a_n = math.pi * (part_outer_radius**2 - r2h**2)
    return 1.0 / (modulus * a_s) + 1.0 / (modulus * a_n)


def turn_shares(*, turns: int, pitch: float, turn_stiffness: float,
                compliance: float) -> np.ndarray:
    """(turns,) the share of the load each turn carries, from the loaded face (sum 1)."""
    beta = math.sqrt(compliance * turn_stiffness / pitch)
    L = turns * pitch
    z = np.arange(turns + 1) * pitch
    if beta * L < 1e-12:
        return np.full(turns, 1.0 / turns)
    T = np.sinh(beta * (L - z)) / math.sinh(beta * L)
    return T[:-1] - T[1:]
