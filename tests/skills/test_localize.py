"""The head localizer (skills/localize.py) against independent plane geometry: circumcentres,
chords and their mirror images computed here in closed form, not by the localizer's grid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from screwsim.skills.localize import HeadLocalizer

R = 8.0e-3
AXIS = np.array([0.0, 0.0, 1.0])


def localizer(estimate=(0.3, 0.0, 0.4), bound=6e-3):
    return HeadLocalizer(estimate=estimate, axis=AXIS, radius=R, error_bound=bound)


def on_rim(centre, angle):
    return np.array([centre[0] + R * math.cos(angle), centre[1] + R * math.sin(angle), 0.4])


def circumcentre(a, b, c):
    """The centre of the circle through three points of the plane (x, y), by the classical
    determinant formula."""
    (ax, ay), (bx, by), (cx, cy) = a[:2], b[:2], c[:2]
    d = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = ((ax**2 + ay**2) * (by - cy) + (bx**2 + by**2) * (cy - ay) + (cx**2 + cy**2) * (ay - by)) / d
    uy = ((ax**2 + ay**2) * (cx - bx) + (bx**2 + by**2) * (ax - cx) + (cx**2 + cy**2) * (bx - ax)) / d
    return np.array([ux, uy])


@pytest.mark.parametrize("angles", [(0.3, 2.0, 4.1), (-1.0, 0.2, 1.4), (1.0, 3.0, 5.5)])
def test_three_rim_points_give_their_circumcentre(angles):
    true = np.array([0.3035, -0.0042])
    loc = localizer()
    pts = [on_rim(true, a) for a in angles]
    for p in pts:
        loc.add_rim(p)
    ref = circumcentre(*pts)
    np.testing.assert_allclose(ref, true, atol=1e-12)  # the oracle itself
    c = loc.centre()
    assert np.hypot(*(c[:2] - ref)) < 0.05e-3
    assert loc.spread() < 0.8e-3


def test_a_chord_leaves_two_mirror_centres_until_a_third_contact():
    # two rim points on a horizontal chord: the centre is on its perpendicular bisector,
    # sqrt(R^2 - (L/2)^2) either side of its midpoint
    true = np.array([0.3, 0.0025])
    a, b = on_rim(true, math.pi + 0.5), on_rim(true, -0.5)
    loc = localizer()
    loc.add_rim(a)
    loc.add_rim(b)
    mid = (a[:2] + b[:2]) / 2
    half = np.hypot(*(b[:2] - a[:2])) / 2
    h = math.sqrt(R**2 - half**2)
    mirrors = [mid + [0.0, h], mid - [0.0, h]]
    P = loc.plausible() + loc.origin[:2]
    for m in mirrors:
        if np.hypot(*(m - loc.origin[:2])) <= 6e-3:   # inside the prior's disc
            assert np.linalg.norm(P - m, axis=1).min() < 0.3e-3
    assert loc.spread() > 1.5 * h  # both kept
    # a touch on the head's top near one mirror's far side rules the other out
    loc.add_inside(np.array([*(true + [0.0, 6.5e-3]), 0.4]))
    c = loc.centre()
    assert np.hypot(*(c[:2] - true)) < 0.3e-3


def test_an_outside_touch_pushes_the_centre_away_and_the_prior_bounds_it():
    est = np.array([0.3, 0.0, 0.4])
    loc = localizer(estimate=est, bound=12e-3)
    loc.add_outside(est)            # nothing under the estimate: the head is >= R away
    P = loc.plausible()
    # R less the touch's margin (0.3 mm) less what the soft constraint (0.15 mm) lets the
    # plausible set reach into it: sqrt(2 * 3.0) * 0.15 mm
    assert np.linalg.norm(P, axis=1).min() >= R - 0.3e-3 - math.sqrt(6.0) * 0.15e-3 - 1e-9
    assert np.linalg.norm(P, axis=1).max() <= 12e-3 + 0.5e-3 + 1e-9
    # no evidence: the plausible set is the prior's whole disc
    free = localizer(bound=4e-3)
    assert free.spread() == pytest.approx(4.5e-3, abs=0.25e-3)


def test_inside_margin_and_coverage_are_the_worst_and_the_share_of_plausible_heads():
    loc = localizer(bound=2e-3)
    q = loc.to_plane(np.array([0.3, 0.0, 0.4]))
    # every plausible centre is within 2.5 mm of the estimate: its point is >= R - 2.5 mm in
    assert loc.inside_margin(q) == pytest.approx(R - 2.5e-3, abs=0.25e-3)
    assert loc.coverage(q, margin=1e-3) == 1.0
    far = q + [R + 2.6e-3, 0.0]
    assert loc.coverage(far, margin=0.0) == 0.0 and loc.inside_margin(far) < 0


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="error_bound must be a finite number in"):
        localizer(bound=-1.0)
    with pytest.raises(ValueError, match="radius must be a finite number in"):
        HeadLocalizer(estimate=(0, 0, 0), axis=AXIS, radius=0.0, error_bound=1e-3)
    with pytest.raises(ValueError, match="sigma must be a finite number in"):
        localizer().add_rim((0.3, 0.0, 0.4), sigma=0.0)
