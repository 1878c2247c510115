"""Where is the screw head? Its centre from the contacts the tool has felt.

The robot knows the head's nominal radius R (the drawing) and a camera estimate of its centre
that is off by at most ``error_bound`` in the head plane. Each contact adds evidence:

- a **rim point** (an edge the search found to be the head's boundary): the centre is R from
  it, to within the point's measurement error ``sigma``;
- an **inside point** (the tip touched the head's flat top there): the centre is within
  R - margin of it;
- an **outside point** (the tip went down there and met no head): the centre is at least
  R - margin from it.

:class:`HeadLocalizer` keeps that evidence and evaluates the negative log-likelihood of every
candidate centre on a grid over the estimate's disc (0.2 mm spacing, refined locally around
the best):

    cost(c) = sum_rim ((|c - r_i| - R) / sigma)^2 / 2 + sum_constraints (violation / sigma)^2 / 2,

with c restricted to the disc |c - estimate| <= error_bound + slack (a uniform prior, plus a
pull of at most 1e-3 towards the estimate that only breaks ties). The
best centre minimizes it; the *plausible set* is the grid points within ``PLAUSIBLE`` of the
minimum (95 % for two degrees of freedom), and its extent (:meth:`spread`) says how well the
head is localized. A grid rather than a local optimizer because two rim points leave two
mirror-image solutions: the grid keeps both until a third contact tells them apart.

Everything is in the head plane's 2-D coordinates (origin at the estimate, axes ``e1``, ``e2``
perpendicular to the screw axis); :meth:`to_plane` and :meth:`to_world` convert. Nothing here
sees the simulator: it is fed the tool's measured positions only.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as v

#: Cost above the minimum that still counts as plausible: half the 95 % quantile of the
#: chi-squared distribution with two degrees of freedom (5.99 / 2).
PLAUSIBLE = 3.0


class HeadLocalizer:
    """The head centre's posterior from the contacts felt so far (see the module).

    Args:
        estimate: the estimated head centre in {w} (3,), m.
        axis: the screw axis in {w} (3,), unit.
        radius: the head's nominal radius R (m).
        error_bound: the estimate's in-plane error bound (m): the prior is uniform in the disc
            of that radius (plus ``slack``) around the estimate.
        slack: added to the prior's radius (m), for the contacts' own error.
        resolution: grid spacing (m).
    """

    def __init__(self, *, estimate, axis, radius: float, error_bound: float,
                 slack: float = 0.5e-3, resolution: float = 0.2e-3):
        self.origin = v.vector("estimate", estimate, 3)
        a = v.vector("axis", axis, 3)
        self.axis = a / np.linalg.norm(a)
        self.radius = v.positive("radius", radius)
        self.error_bound = v.real("error_bound", error_bound, low=0.0, high=0.05)
        self.slack = v.real("slack", slack, low=0.0, high=0.01)
        self.resolution = v.positive("resolution", resolution)
        seed = np.array([1.0, 0.0, 0.0]) if abs(self.axis[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = seed - (seed @ self.axis) * self.axis
        self.e1 = e1 / np.linalg.norm(e1)
        self.e2 = np.cross(self.axis, self.e1)
        self.rim: list[tuple[np.ndarray, float]] = []      # (point, sigma)
        self.inside: list[tuple[np.ndarray, float]] = []   # (point, margin)
        self.outside: list[tuple[np.ndarray, float]] = []  # (point, margin)
        r = self.error_bound + self.slack
        n = int(math.ceil(r / self.resolution))
        g = np.arange(-n, n + 1) * self.resolution
        X, Y = np.meshgrid(g, g, indexing="ij")
        keep = X**2 + Y**2 <= r * r
        self._grid = np.stack([X[keep], Y[keep]], axis=1)
        self._cache = None

    # -- frames ---------------------------------------------------------------------------
    def to_plane(self, p) -> np.ndarray:
        """A point of {w} (3,) in the plane's coordinates (2,), m."""
        d = np.asarray(p, dtype=float) - self.origin
        return np.array([d @ self.e1, d @ self.e2])

    def to_world(self, c, height_point=None) -> np.ndarray:
        """Plane coordinates (2,) back to {w} (3,): in the plane through ``height_point`` (3,)
        (default the estimate) perpendicular to the axis."""
        base = self.origin if height_point is None else \
            self.origin + ((np.asarray(height_point) - self.origin) @ self.axis) * self.axis
        return base + c[0] * self.e1 + c[1] * self.e2

    def direction_to_world(self, u) -> np.ndarray:
        """A plane direction (2,) as a horizontal direction of {w} (3,)."""
        return u[0] * self.e1 + u[1] * self.e2

    def direction_to_plane(self, d) -> np.ndarray:
        """A direction of {w} (3,) projected on the plane (2,), unit."""
        u = np.array([np.asarray(d) @ self.e1, np.asarray(d) @ self.e2])
        return u / np.linalg.norm(u)

    # -- evidence -------------------------------------------------------------------------
    def add_rim(self, p, sigma: float = 0.3e-3) -> None:
        """A point of {w} on the head's rim, measured to within ``sigma`` (m)."""
        self.rim.append((self.to_plane(p), v.positive("sigma", sigma)))
        self._cache = None

    def add_inside(self, p, margin: float = 0.3e-3) -> None:
        """The tip touched the head's top at p ({w}): the centre is within R - margin."""
        self.inside.append((self.to_plane(p), v.real("margin", margin, low=0.0)))
        self._cache = None

    def add_outside(self, p, margin: float = 0.3e-3) -> None:
        """The tip went down at p ({w}) and met no head: the centre is at least R - margin
        from it."""
        self.outside.append((self.to_plane(p), v.real("margin", margin, low=0.0)))
        self._cache = None

    # -- posterior ------------------------------------------------------------------------
    def cost(self, c) -> np.ndarray:
        """The negative log-likelihood (up to a constant) of centres c (..., 2) in the plane
        (inf outside the prior's disc)."""
        c = np.asarray(c, dtype=float)
        total = np.zeros(c.shape[:-1])
        R = self.radius
        sig = 0.15e-3  # the softness of the inside / outside constraints (m)
        for r, s in self.rim:
            total += 0.5 * ((np.linalg.norm(c - r, axis=-1) - R) / s) ** 2
        for q, m in self.inside:
            excess = np.maximum(np.linalg.norm(c - q, axis=-1) - (R - m), 0.0)
            total += 0.5 * (excess / sig) ** 2
        for o, m in self.outside:
            short = np.maximum((R - m) - np.linalg.norm(c - o, axis=-1), 0.0)
            total += 0.5 * (short / sig) ** 2
        r = np.linalg.norm(c, axis=-1)
        # a vanishing pull to the estimate (at most 1e-3): where the evidence cannot choose
        # (none yet, or a whole arc of equal cost) the best centre is the one nearest to it
        total += 1e-3 * 0.5 * (r / (self.error_bound + self.slack)) ** 2
        return np.where(r > self.error_bound + self.slack, np.inf, total)

    def _posterior(self):
        if self._cache is None:
            cost = self.cost(self._grid)
            i = int(np.argmin(cost))
            best = self._grid[i]
            # refine around the best grid point
            h = self.resolution
            g = np.linspace(-h, h, 11)
            X, Y = np.meshgrid(g, g, indexing="ij")
            local = best + np.stack([X.ravel(), Y.ravel()], axis=1)
            lc = self.cost(local)
            j = int(np.argmin(lc))
            if lc[j] < cost[i]:
                best, low = local[j], float(lc[j])
            else:
                low = float(cost[i])
            plausible = self._grid[cost <= low + PLAUSIBLE]
            if not len(plausible):
                plausible = best[None, :]
            self._cache = (best, low, plausible)
        return self._cache

    def best(self) -> np.ndarray:
        """The most likely centre, in the plane (2,)."""
        return self._posterior()[0].copy()

    def centre(self, height_point=None) -> np.ndarray:
        """The most likely centre in {w} (3,), in the plane through ``height_point``."""
        return self.to_world(self.best(), height_point)

    def plausible(self) -> np.ndarray:
        """The grid centres (k, 2) whose cost is within PLAUSIBLE of the best."""
        return self._posterior()[2]

    def residual(self) -> float:
        """The best centre's cost: large when the evidence contradicts itself (a drive edge
        taken for the rim, say)."""
        return self._posterior()[1]

    def spread(self) -> float:
        """How far the plausible centres reach from the best one (m): the localization's
        uncertainty (the grid's resolution at best)."""
        b, _, P = self._posterior()
        return float(max(np.linalg.norm(P - b, axis=1).max(), self.resolution))

    def inside_margin(self, q) -> float:
        """How far inside the head the plane point q (2,) is for the worst plausible centre:
        min over plausible c of (R - |c - q|) (m; negative: some plausible head misses q)."""
        P = self.plausible()
        return float(self.radius - np.linalg.norm(P - np.asarray(q), axis=1).max())

    def coverage(self, q, margin: float, *, sample: int = 3000):
        """The share of plausible centres whose head holds q at least ``margin`` inside its rim:
        how likely a touch at q lands on the head's top. ``q``: one plane point (2,) -> a float,
        or (k, 2) -> (k,). The plausible set is thinned to about ``sample`` centres."""
        P = self.plausible()
        P = P[:: max(1, len(P) // sample)]
        q = np.asarray(q, dtype=float)
        d = np.linalg.norm(np.atleast_2d(q)[:, None, :] - P[None, :, :], axis=2)
        share = (d <= self.radius - margin).mean(axis=1)
        return float(share[0]) if q.ndim == 1 else share
