"""Poses, twists and independent oracles shared by the thread-model tests."""

from __future__ import annotations

import math

import numpy as np


def rotation(axis, angle: float) -> np.ndarray:
    """Rotation matrix about ``axis`` by ``angle`` (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


def tilted(X: np.ndarray, axis, angle: float, pivot) -> np.ndarray:
    """X rotated by ``angle`` about ``axis`` (in {h}) through the point ``pivot`` (in {h})."""
    R = rotation(axis, angle)
    c = np.asarray(pivot, dtype=float)
    Y = X.copy()
    Y[:3, :3] = R @ X[:3, :3]
    Y[:3, 3] = c + R @ (X[:3, 3] - c)
    return Y


def random_pose(model, rng, *, max_offset=4e-4, max_tilt=0.03, axial=4e-4, turns=None):
    """A random screw pose near the hole: random turn and insertion, axial, lateral and tilt
    errors (tilt about a random point of the screw axis)."""
    geo = model.screw
    lo, hi = turns if turns is not None else (-1.0, geo.turns + 1.0)
    X = model.centred_pose(rng.uniform(lo, hi), axial_offset=rng.uniform(-axial, axial))
    d = rng.normal(size=2)
    X[:2, 3] += rng.uniform(0, max_offset) * d / np.linalg.norm(d)
    pivot = X[:3, 3] + X[:3, 2] * rng.uniform(0, geo.length)
    return tilted(X, [*rng.normal(size=2), 0.0], rng.uniform(0, max_tilt), pivot)


def random_twist(rng, *, v=2e-3, w=2.0) -> np.ndarray:
    return np.concatenate([rng.uniform(-v, v, 3), rng.uniform(-w, w, 3)])


def screw_motion_twist(geo, omega: float) -> np.ndarray:
    """V_hs of the free screw motion about h_z: turning at omega, advancing kappa omega."""
    return np.array([0.0, 0.0, omega * geo.lead_per_radian, 0.0, 0.0, omega])


def exact_overlap_area(screw_profile: np.ndarray, hole_profile: np.ndarray) -> float:
    """Integral of max(0, r_screw(z) - r_hole(z)) dz over the common z-range, exact for the two
    polylines: both are linear between the merged breakpoints, and on each such interval the
    positive part of a linear function integrates in closed form."""
    if len(screw_profile) == 0 or len(hole_profile) == 0:  # (a screw out of the domain)
        return 0.0
    sz, sr = screw_profile[:, 1], screw_profile[:, 0]
    hz, hr = hole_profile[:, 1], hole_profile[:, 0]
    z_lo, z_hi = max(sz[0], hz[0]), min(sz[-1], hz[-1])
    if not z_lo < z_hi:
        return 0.0
    z = np.unique(np.concatenate([sz, hz, [z_lo, z_hi]]))
    z = z[(z >= z_lo) & (z <= z_hi)]
    d = np.interp(z, sz, sr) - np.interp(z, hz, hr)
    a, b, h = d[:-1], d[1:], np.diff(z)
    both = (a >= 0) & (b >= 0)
    area = np.sum(0.5 * h[both] * (a[both] + b[both]))
    one = (np.maximum(a, b) > 0) & ~both  # a sign change: a triangle of height max(a, b)
    top = np.maximum(a[one], b[one])
    area += np.sum(0.5 * h[one] * top * top / (top - np.minimum(a[one], b[one])))
    return float(area)


def polygon_area_centroid(poly: np.ndarray):
    """Signed shoelace area (positive counter-clockwise) and centroid of a closed polygon."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    area = 0.5 * cr.sum()
    cx = ((x + xn) * cr).sum() / (6 * area)
    cy = ((y + yn) * cr).sum() / (6 * area)
    return area, np.array([cx, cy])
