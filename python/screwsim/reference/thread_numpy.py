"""A plain NumPy reference of the thread-interaction model (docs/THREAD_MODEL.md).

Written apart from the C++ core and for clarity, not speed: explicit 3-D vectors for every
vertex and force, the sweep as "interpolate both profiles on the merged breakpoints", strip
integrals by Gauss-Legendre quadrature (exact for the quadratic integrands), forces in {h}
coordinates. It defines the same model, so the tests compare the two to round-off.

All lengths in m, angles in rad; a thread is any object with ``pitch``, ``major_radius``,
``minor_radius`` and ``length`` (e.g. :class:`screwsim.ThreadGeometry`).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

_GAUSS_T, _GAUSS_W = np.polynomial.legendre.leggauss(3)  # on [-1, 1]

# The model's domain (docs/THREAD_MODEL.md, "Domain"; the C++ core's kMaxTilt, ...).
MAX_TILT = math.pi / 6.0  # rad
MAX_LINEAR_SPEED = 1.0e3  # m/s
MAX_ANGULAR_SPEED = 1.0e4  # rad/s


def pose_domain(screw, hole, X_hs):
    """Where the pose lies: ``(domain, tilt, radial_offset)``, domain ``"in_domain"``,
    ``"out_of_hole"`` or ``"outside"`` (docs/THREAD_MODEL.md, "Domain").

    The tilt is the angle between the screw's axis s_z and -h_z. The band is the part of the
    screw's axis (tip to end) at depths z in (-c1 sin(tilt) - p, depth + c1 sin(tilt) + p), the
    axis points whose cross-section can reach the threaded slab [0, depth] with a pitch to
    spare; ``radial_offset`` is its largest distance from the hole axis (0 without a band).
    In the domain: tilt <= MAX_TILT and a band within ``hole.major_radius -
    screw.minor_radius`` of the hole axis. Otherwise out of the hole when the screw's solid
    (radius c1 about the axis) lies wholly at z <= 0 or z >= depth, else outside. A pose with
    a non-finite entry is out of the hole.
    """
    X_hs = np.asarray(X_hs, dtype=float)
    if not np.all(np.isfinite(X_hs)):
        return "out_of_hole", 0.0, 0.0
    axis, tip = X_hs[:3, 2], X_hs[:3, 3]
    end = tip + screw.length * axis
    sin_tilt = math.hypot(axis[0], axis[1])
    tilt = math.atan2(sin_tilt, -axis[2])
    reach = screw.major_radius * sin_tilt
    lo, hi = -reach - screw.pitch, hole.length + reach + screw.pitch
    # the band as the fractions [a, b] of the way from the tip to the end (z linear in it)
    dz = end[2] - tip[2]
    if dz != 0.0:
        f_lo, f_hi = sorted(((lo - tip[2]) / dz, (hi - tip[2]) / dz))
        a, b = max(0.0, f_lo), min(1.0, f_hi)
    else:
        a, b = (0.0, 1.0) if lo < tip[2] < hi else (1.0, 0.0)
    radial = 0.0
    if a < b:
        radial = max(math.hypot(*(tip + f * (end - tip))[:2]) for f in (a, b))
        if tilt <= MAX_TILT and radial <= hole.major_radius - screw.minor_radius:
            return "in_domain", tilt, radial
    top = max(tip[2], end[2]) + reach
    bottom = min(tip[2], end[2]) - reach
    return ("outside" if top > 0.0 and bottom < hole.length else "out_of_hole"), tilt, radial


def _bounded(x, bound):
    """x scaled down to norm ``bound`` where it is longer."""
    n = float(np.linalg.norm(x))
    return x * (bound / n) if n > bound else x


def flank_slope(thread):
    """s = |dr/du| along a flank of the triangle wave: 2 (c1 - c2) / p."""
    return 2.0 * (thread.major_radius - thread.minor_radius) / thread.pitch


def profile_radius(thread, w):
    """Triangle-wave radius at axial distance ``w`` from a crest (crest c1, roots c2)."""
    w = np.asarray(w, dtype=float)
    slope = flank_slope(thread)
    return thread.major_radius - slope * np.abs(w - thread.pitch * np.round(w / thread.pitch))


def _grid(phase, half, top):
    """The ends 0 and ``top`` and every triangle-wave vertex phase + m half strictly between."""
    m = np.arange(math.floor(-phase / half) - 1, math.ceil((top - phase) / half) + 2)
    u = phase + m * half
    return np.concatenate([[0.0], u[(u > 0.0) & (u < top)], [top]])


def screw_profile(screw, X_hs, phi):
    """The screw's section at ``phi``: (n, 2) vertices (rho, z) with z ascending, and the (n-1,)
    flank slopes dr/du of its segments along the screw's own axis.

    Each vertex of the screw's half-plane that is parallel to the section is turned along its
    helix onto the section's plane (the angle to first order, the point on the helix to second
    order), then projected.
    """
    X_hs = np.asarray(X_hs, dtype=float)
    R, t = X_hs[:3, :3], X_hs[:3, 3]
    e_rho = np.array([math.cos(phi), math.sin(phi), 0.0])
    m = np.array([-math.sin(phi), math.cos(phi), 0.0])  # normal of the section's plane
    e_z = np.array([0.0, 0.0, 1.0])
    a = R.T @ m
    u = np.array([a[1], -a[0], 0.0])
    if np.linalg.norm(u) < 1e-12:
        u = np.array([(R.T @ e_rho)[0], (R.T @ e_rho)[1], 0.0])
    u /= np.linalg.norm(u)
    if (R @ u) @ e_rho < 0.0:
        u = -u
    u_perp = np.cross(e_z, u)
    kappa = screw.pitch / (2.0 * math.pi)
    phase = (kappa * math.atan2(u[1], u[0])) % screw.pitch
    u_ax = _grid(phase, 0.5 * screw.pitch, screw.length)
    r = profile_radius(screw, u_ax - phase)

    points = []
    for r_i, u_i in zip(r, u_ax):
        # the angle delta along the helix that reaches the plane m . q = 0, to first order
        base = t + R @ (r_i * u + u_i * e_z)
        tangent = R @ (r_i * u_perp + kappa * e_z)
        den = tangent @ m
        delta = -(base @ m) / den if abs(den) > 0.1 * r_i else 0.0
        # the helix point at that angle, to second order: cos(delta) ~ 1 - delta^2 / 2
        p_s = r_i * (1.0 - 0.5 * delta**2) * u + r_i * delta * u_perp + (u_i + kappa * delta) * e_z
        q = t + R @ p_s
        points.append((q @ e_rho, q[2]))
    prof = np.array(points)
    # flank of each segment: falling from a crest (-s) in the first half period, else rising
    s = flank_slope(screw)
    mid = 0.5 * (u_ax[1:] + u_ax[:-1]) - phase
    frac = (mid / screw.pitch) % 1.0
    slopes = np.where(frac < 0.5, -s, s)
    if prof[-1, 1] < prof[0, 1]:
        prof = prof[::-1].copy()
        slopes = slopes[::-1].copy()
    prof[:, 1] = np.maximum.accumulate(prof[:, 1])
    return prof, slopes


def hole_profile(hole, phi):
    """The hole's section at ``phi``: (m, 2) vertices (rho, z), z ascending over [0, depth]."""
    kappa = hole.pitch / (2.0 * math.pi)
    phase = (kappa * (phi % (2.0 * math.pi))) % hole.pitch
    z = _grid(phase, 0.5 * hole.pitch, hole.length)
    return np.column_stack([profile_radius(hole, z - phase), z])


def _strip_moments(za, zb, rs, rh):
    """(area, int z dA, int rho dA) of {rh(z) < rho < rs(z), za < z < zb}, rs/rh callables."""
    z = 0.5 * (za + zb) + 0.5 * (zb - za) * _GAUSS_T
    w = 0.5 * (zb - za) * _GAUSS_W
    d = rs(z) - rh(z)
    return (w @ d, w @ (z * d), w @ (0.5 * (rs(z) ** 2 - rh(z) ** 2)))


def penetration(screw_prof, slopes, hole_prof):
    """The penetration regions of two section profiles.

    Returns a list of regions; each region is a dict with ``polygon`` ((K, 2), counter-
    clockwise), ``area``, ``centroid`` (rho, z), ``mr`` (int rho dA) and ``slope``, the flank
    slope dr/du (+-s) whose normal the region's force takes:

    - the mean of the screw segments' slopes over the region's *facing* strips (a screw and a
      hole flank of the same orientation, drho/dz of one sign: flank against flank), weighted
      by their int rho dA. A region on one flank pair gets that flank's +-s; one that spans a
      screw root holding the hole's crest (a lateral offset beyond the root clearance) lies on
      both screw flanks and gets their weighted mean, which moves continuously between -s and
      +s as the crest moves across the root. The other strips (a crest corner past the facing
      flanks) press on the facing flanks and do not weigh in.
    - a region without a facing strip (crest against crest): the slope of the screw segment
      whose z-range holds the centroid (the paper's rule).
    """
    sz, sr = screw_prof[:, 1], screw_prof[:, 0]
    hz, hr = hole_prof[:, 1], hole_prof[:, 0]
    z_lo, z_hi = max(sz[0], hz[0]), min(sz[-1], hz[-1])
    if not z_lo < z_hi:
        return []
    zs = np.unique(np.concatenate([sz, hz, [z_lo, z_hi]]))
    zs = zs[(zs >= z_lo) & (zs <= z_hi)]

    def r_screw(z):
        return np.interp(z, sz, sr)

    def r_hole(z):
        return np.interp(z, hz, hr)

    regions, current = [], None
    for za, zb in itertools.pairwise(zs):
        seg = int(np.searchsorted(sz, 0.5 * (za + zb), side="right")) - 1
        seg = min(max(seg, 0), len(slopes) - 1)
        da, db = r_screw(za) - r_hole(za), r_screw(zb) - r_hole(zb)
        if current is not None and not da > 0:
            regions.append(current)
            current = None
        # the part of the strip where d = r_screw - r_hole > 0 (d is linear in z)
        if da > 0 and db > 0:
            part = (za, zb)
        elif da > 0 or db > 0:
            zc = za + (zb - za) * da / (da - db)
            part = (za, zc) if da > 0 else (zc, zb)
        else:
            continue
        if part[1] > part[0]:
            a, mz, mr = _strip_moments(part[0], part[1], r_screw, r_hole)
            if current is None:
                current = {"z": [part[0]], "pieces": [], "facing_mr": 0.0, "facing_gmr": 0.0}
            current["z"].append(part[1])
            # facing: both radii rise along the strip, or both fall
            if (r_screw(part[1]) > r_screw(part[0])) == (r_hole(part[1]) > r_hole(part[0])):
                current["facing_mr"] += mr
                current["facing_gmr"] += mr * slopes[seg]
            pieces = current["pieces"]
            if pieces and pieces[-1]["seg"] == seg:
                pieces[-1]["area"] += a
                pieces[-1]["mz"] += mz
                pieces[-1]["mr"] += mr
            else:
                pieces.append({"seg": seg, "slope": slopes[seg], "area": a, "mz": mz, "mr": mr})
        if current is not None and not db > 0:  # the region ends inside this strip
            regions.append(current)
            current = None
    if current is not None:
        regions.append(current)

    out = []
    for reg in regions:
        z = np.array(reg["z"])
        top = np.column_stack([r_screw(z), z])
        bottom = np.column_stack([r_hole(z), z])[::-1]
        if abs(bottom[0, 0] - top[-1, 0]) <= 1e-12 * abs(top[-1, 0]):  # closes in a point
            bottom = bottom[1:]
        if len(bottom) and abs(bottom[-1, 0] - top[0, 0]) <= 1e-12 * abs(top[0, 0]):
            bottom = bottom[:-1]
        area = sum(p["area"] for p in reg["pieces"])
        if not area > 0:
            continue
        mr = sum(p["mr"] for p in reg["pieces"])
        centroid = np.array([mr, sum(p["mz"] for p in reg["pieces"])]) / area
        if reg["facing_mr"] > 0:
            slope = reg["facing_gmr"] / reg["facing_mr"]
        else:
            seg = int(np.searchsorted(sz, centroid[1], side="left")) - 1
            slope = slopes[min(max(seg, 0), len(slopes) - 1)]
        out.append(
            {
                "polygon": np.vstack([top, bottom]),
                "area": area,
                "centroid": centroid,
                "mr": mr,
                "slope": slope,
            }
        )
    return out


def section(screw, hole, phi, X_hs):
    """Section at ``phi``: dict with ``screw_profile``, ``hole_profile``, ``regions`` (list of
    polygons), ``region_areas``, ``region_centroids`` and ``overlap_area``. Out of the domain
    (:func:`pose_domain`): the hole's profile only."""
    hp = hole_profile(hole, phi)
    if pose_domain(screw, hole, X_hs)[0] != "in_domain":
        return {
            "screw_profile": np.zeros((0, 2)),
            "hole_profile": hp,
            "regions": [],
            "region_areas": np.zeros(0),
            "region_centroids": np.zeros((0, 2)),
            "overlap_area": 0.0,
        }
    sp, slopes = screw_profile(screw, X_hs, phi)
    regs = penetration(sp, slopes, hp)
    return {
        "screw_profile": sp,
        "hole_profile": hp,
        "regions": [r["polygon"] for r in regs],
        "region_areas": np.array([r["area"] for r in regs]),
        "region_centroids": np.array([r["centroid"] for r in regs]).reshape(-1, 2),
        "overlap_area": float(sum(r["area"] for r in regs)),
    }


def _labelled_section(screw, hole, X_hs, phi):
    """The section at ``phi`` for the wrench: its force-carrying regions (``mr`` > 0), each
    with the ``label`` of the hole flank under its centroid, the largest penetration
    d = r_screw - r_hole per hole flank (``gap``: label -> max of d at the ends of the merged
    strips whose midpoint is on that flank, negative where the flank is clear) and the labels
    in contact. Hole flank ``m`` is z in [lam + m p/2, lam + (m + 1) p/2], lam = kappa phi
    mod p (phi in [0, 2 pi)): the same helicoid flank keeps its label as phi grows, and has
    label m + 2 after a full turn."""
    sp, slopes = screw_profile(screw, X_hs, phi)
    hp = hole_profile(hole, phi)
    lam = (hole.pitch / (2.0 * math.pi) * (phi % (2.0 * math.pi))) % hole.pitch
    half = 0.5 * hole.pitch
    regs = [r for r in penetration(sp, slopes, hp) if r["mr"] > 0]
    for r in regs:
        r["label"] = math.floor((r["centroid"][1] - lam) / half)
    gap = {}
    sz, sr, hz, hr = sp[:, 1], sp[:, 0], hp[:, 1], hp[:, 0]
    z_lo, z_hi = max(sz[0], hz[0]), min(sz[-1], hz[-1])
    if z_lo < z_hi:
        zs = np.unique(np.concatenate([sz, hz, [z_lo, z_hi]]))
        zs = zs[(zs >= z_lo) & (zs <= z_hi)]
        d = np.interp(zs, sz, sr) - np.interp(zs, hz, hr)
        for k in range(len(zs) - 1):
            m = math.floor((0.5 * (zs[k] + zs[k + 1]) - lam) / half)
            gap[m] = max(gap.get(m, -math.inf), d[k], d[k + 1])
    return regs, gap, {r["label"] for r in regs}


def refined_intervals(gaps, contacts):
    """Which hole flanks (labels) each interval [phi_j, phi_j+1] integrates finely, from the
    base sections' ``gaps`` and ``contacts`` (lists over j, as :func:`_labelled_section`).

    A flank whose contact starts or ends between two sections (in contact at one, not at the
    other) has its whole contact run refined, from the interval where it starts to the one
    where it ends, when the run covers at most half the sections: refining only the ends
    would leave the run's inner intervals with trapezoid errors that no longer cancel, and a
    longer run (a partial first or last turn of a loaded thread) is a wide, smooth bump that
    the plain sections integrate well. A flank clear at both ends of an interval is refined there
    when its penetration, extrapolated from the neighbouring sections, may reach zero inside
    (a contact narrower than the sections' spacing). Labels m - 1 and m + 1 are refined with
    m (a region near a hole vertex changes label). Returns a list of label sets over j."""
    n = len(gaps)
    flags = [set() for _ in range(n)]

    def at(m, i):  # label m of section j in [0, n), seen at the unwrapped section i
        return m + 2 * (i // n), i % n

    def touching(m, i):
        mm, jj = at(m, i)
        return bool({mm - 1, mm, mm + 1} & contacts[jj])

    def flag(i, m):  # interval starting at the unwrapped section i
        mm, jj = at(m, i)
        flags[jj] |= {mm - 1, mm, mm + 1}

    def gap_at(m, i):
        mm, jj = at(m, i)
        return gaps[jj].get(mm, -math.inf)

    for j in range(n):
        s = 2 if j == n - 1 else 0
        right = (j + 1) % n
        labels = (set(gaps[j]) | contacts[j] | {m - s for m in contacts[right]}
                  | {m - s for m in gaps[right]})
        for m in sorted(labels):
            a, b = m in contacts[j], (m + s) in contacts[right]
            if a != b:
                step, i0 = (1, j + 1) if b else (-1, j)
                run = 0
                while run < n and touching(m, i0 + step * run):
                    run += 1
                if run > n // 2:  # a long run: its ends are smooth enough (see above)
                    continue
                for k in range(-1, run + 1):
                    i = i0 + step * k
                    flag(i if step == 1 else i - 1, m)
            elif not a:
                if touching(m, j) or touching(m, j + 1):
                    continue
                gl, gr = gap_at(m, j), gap_at(m, j + 1)
                # a flank that one of the profiles' ends leaves inside the interval has a
                # gap at one end only (the thread's first or last turn): its trend comes
                # from the neighbouring section on that side
                slope = abs(gr - gl) if math.isfinite(gl) and math.isfinite(gr) else 0.0
                for x, y in ((gap_at(m, j - 1), gl), (gap_at(m, j + 2), gr)):
                    if math.isfinite(x) and math.isfinite(y):
                        slope = max(slope, abs(y - x))
                if max(gl, gr) + slope > 0.0:
                    flag(j, m)
    return flags


# Refinement only pays where the refined flanks carry a good part of the load: with a thread
# loaded all round, the runs that start and end are the partial first and last turns, whose
# mild kinks the plain sections integrate well (THREAD_MODEL.md, "Integration over phi").
REFINE_SHARE = 0.1


def _worth_refining(flags, regions):
    """False when the base elements on flagged flanks carry less than REFINE_SHARE of the
    base sections' overlap volume (``regions``: per section, its labelled regions)."""
    n = len(flags)
    total = flagged = 0.0
    for j in range(n):
        left, shift = flags[j - 1], 2 if j == 0 else 0
        for reg in regions[j]:
            total += reg["mr"]
            if reg["label"] in flags[j] or (reg["label"] - shift) in left:
                flagged += reg["mr"]
    return not flagged < REFINE_SHARE * total


def wrench(
    screw, hole, X_hs, V_hs=None, *, stiffness, friction, slip_velocity, sections, damping=0.0,
    refine=1,
):
    """Wrench (6,) of the hole on the screw in {h}, torque about the origin of {s}.

    Integration over phi: the trapezoidal rule on ``sections`` sections, and on the intervals
    that :func:`refined_intervals` picks, for the hole flanks it picks there, the trapezoidal
    rule on ``refine`` times finer steps (``refine=1``: plain sections).

    Out of the domain (:func:`pose_domain`) the wrench and the by-products are zero; a twist
    faster than MAX_LINEAR_SPEED or MAX_ANGULAR_SPEED is scaled down to it (the C++ core
    does the same; the Python API refuses both).

    Also returns a dict of by-products: ``normal_sum``, ``friction_sum``, ``overlap_volume``,
    ``normal_force``, ``friction_force``, ``refined`` (intervals refined).
    """
    X_hs = np.asarray(X_hs, dtype=float)
    if pose_domain(screw, hole, X_hs)[0] != "in_domain":
        zero = {"normal_sum": 0.0, "friction_sum": 0.0, "overlap_volume": 0.0,
                "normal_force": np.zeros(3), "friction_force": np.zeros(3), "refined": 0}
        return np.zeros(6), zero
    R, t = X_hs[:3, :3], X_hs[:3, 3]
    V = np.zeros(6) if V_hs is None else np.asarray(V_hs, dtype=float)
    v, w = _bounded(V[:3], MAX_LINEAR_SPEED), _bounded(V[3:], MAX_ANGULAR_SPEED)
    kappa = screw.pitch / (2.0 * math.pi)
    s2 = flank_slope(screw) ** 2
    n, K = sections, refine
    dphi = 2.0 * math.pi / n
    base = [_labelled_section(screw, hole, X_hs, dphi * j) for j in range(n)]
    flags = [set() for _ in range(n)]
    if K > 1:
        flags = refined_intervals([b[1] for b in base], [b[2] for b in base])
        if not _worth_refining(flags, [b[0] for b in base]):
            flags = [set() for _ in range(n)]
    elements = []  # (phi, region, weight)
    for j in range(n):
        left, shift = flags[j - 1], 2 if j == 0 else 0
        for reg in base[j][0]:
            m = reg["label"]
            wl = dphi / (2 * K) if (m - shift) in left else 0.5 * dphi
            wr = dphi / (2 * K) if m in flags[j] else 0.5 * dphi
            elements.append((dphi * j, reg, wl + wr))
    for j in range(n):
        if not flags[j]:
            continue
        for i in range(1, K):
            phi = dphi * j + i * (dphi / K)
            for reg in _labelled_section(screw, hole, X_hs, phi)[0]:
                if reg["label"] in flags[j]:
                    elements.append((phi, reg, dphi / K))
    force, torque = np.zeros(3), np.zeros(3)
    normal_force, friction_force = np.zeros(3), np.zeros(3)
    normal_sum = friction_sum = volume = 0.0
    for phi, reg, weight in elements:
        e_rho = np.array([math.cos(phi), math.sin(phi), 0.0])
        rho_c, z_c = reg["centroid"]
        q = rho_c * e_rho + np.array([0.0, 0.0, z_c])  # the centroid in {h}
        x, y, _ = R.T @ (q - t)
        r = math.hypot(x, y)
        g = reg["slope"]
        e_r = np.array([x / r, y / r, 0.0])
        e_th = np.array([-y / r, x / r, 0.0])
        n_s = e_r + g * kappa / r * e_th - g * np.array([0.0, 0.0, 1.0])
        nrm = R @ (n_s / np.linalg.norm(n_s))  # outward flank normal, in {h}
        # on one flank (g = +-s) the force is N along the normal; a region across a crest or
        # root (|g| < s) gets the sum of its parts' forces on either flank, applied at its
        # centroid: N n_s / |n_s(s)|, shorter than N
        scale = np.linalg.norm(n_s) / math.sqrt(1.0 + s2 * (1.0 + (kappa / r) ** 2))
        N = stiffness * reg["mr"] * weight  # k * volume
        vel = v + np.cross(w, q - t)
        N = max(0.0, N * (1.0 + damping * (vel @ nrm)))  # Hunt-Crossley damping
        v_t = vel - (vel @ nrm) * nrm
        f_n = -N * scale * nrm
        f_t = -friction * N * v_t / math.sqrt(v_t @ v_t + slip_velocity**2)
        force += f_n + f_t
        torque += np.cross(q - t, f_n + f_t)
        normal_force += f_n
        friction_force += f_t
        normal_sum += N
        friction_sum += float(np.linalg.norm(f_t))
        volume += reg["mr"] * weight
    details = {
        "normal_sum": normal_sum,
        "friction_sum": friction_sum,
        "overlap_volume": volume,
        "normal_force": normal_force,
        "friction_force": friction_force,
        "refined": sum(1 for f in flags if f),
    }
    return np.concatenate([force, torque]), details
