"""Screw sizes: the paper's screw and ISO metric slotted cheese-head screws.

All lengths in metres. The thread is a symmetric triangular profile (paper III-A):
crest on the major radius, roots on the minor radius, pitch ``p``.

Sources (facts, not code):
- Paper screw (Tang & Jia, footnote 3, corrected as decided in SPEC "Decisions"):
  p = 1.30 mm, major radius 5.0 mm, minor radius 3.8 mm, slot 2.00 mm wide; head
  like an ISO 1207 M10 cheese head (head diameter 16 mm, height 6 mm, slot depth 2.5 mm).
- ISO 261/262 coarse pitches; ISO 1207 (slotted cheese head) head diameter d_k,
  head height k, slot width n and slot depth t (nominal values). M12 is outside
  ISO 1207's range; its head follows DIN 84 (nominal).
- Minor radius of the external thread: d3 / 2 = d / 2 - 0.61343 P (ISO 724 basic profile).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from . import _validate as v

STEEL_DENSITY = 7850.0  # kg/m^3

# size: (pitch, nominal diameter d, head diameter d_k, head height k, slot width n, slot depth t), mm
ISO_CHEESE_HEAD = {
    "M3": (0.50, 3.0, 5.5, 2.0, 0.8, 0.85),
    "M4": (0.70, 4.0, 7.0, 2.6, 1.2, 1.1),
    "M5": (0.80, 5.0, 8.5, 3.3, 1.2, 1.3),
    "M6": (1.00, 6.0, 10.0, 3.9, 1.6, 1.6),
    "M8": (1.25, 8.0, 13.0, 5.0, 2.0, 2.0),
    "M10": (1.50, 10.0, 16.0, 6.0, 2.5, 2.4),
    "M12": (1.75, 12.0, 18.0, 7.0, 3.0, 2.8),
}


#: The range of each ScrewSpec field: machine screws from M1 to M100 (ISO 261 spans pitches
#: 0.25-6 mm, diameters 1-100 mm), shanks 1 mm to 0.3 m, and materials from plastics
#: (~900 kg/m^3) to tungsten (19300 kg/m^3). Outside these the scene's meshes and contacts are
#: not meant to work (a 1e6 m shank defeats MuJoCo's mesh compiler).
_BOUNDS = {
    "pitch": (0.1e-3, 10e-3), "major_radius": (0.5e-3, 0.05), "minor_radius": (0.25e-3, 0.05),
    "length": (1e-3, 0.3), "head_radius": (0.75e-3, 0.1), "head_height": (0.3e-3, 0.1),
    "slot_width": (0.1e-3, 0.05), "slot_depth": (0.1e-3, 0.1), "density": (500.0, 25000.0),
}


@dataclass(frozen=True)
class ScrewSpec:
    """Geometry of a slotted cheese-head screw (SI units).

    Attributes:
        name: label used in logs and tables.
        pitch: thread pitch p (m).
        major_radius: crest radius c1 (m).
        minor_radius: root radius c2 (m), 0 < c2 < c1.
        length: threaded shank length below the head (m).
        head_radius: head radius (m), larger than ``major_radius``.
        head_height: head height (m).
        slot_width: slot (drive) width (m), less than the head diameter.
        slot_depth: slot depth (m), less than ``head_height``.
        density: material density (kg/m^3), used for the screw's mass and inertia.
    """

    name: str = "paper"
    pitch: float = 1.30e-3
    major_radius: float = 5.0e-3
    minor_radius: float = 3.8e-3
    length: float = 20.0e-3
    head_radius: float = 8.0e-3
    head_height: float = 6.0e-3
    slot_width: float = 2.00e-3
    slot_depth: float = 2.5e-3
    density: float = STEEL_DENSITY

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a string, got {type(self.name).__name__}")
        for f, (low, high) in _BOUNDS.items():
            v.real(f, getattr(self, f), low=low, high=high)
        if not self.minor_radius < self.major_radius:
            raise ValueError(
                f"minor_radius must be in (0, major_radius={self.major_radius}), "
                f"got {self.minor_radius}")
        if not self.head_radius > self.major_radius:
            raise ValueError(
                f"head_radius must exceed major_radius={self.major_radius}, got {self.head_radius}")
        if not self.slot_width < 2.0 * self.head_radius:
            raise ValueError(
                f"slot_width must be less than the head diameter {2 * self.head_radius}, "
                f"got {self.slot_width}")
        if not self.slot_depth < self.head_height:
            raise ValueError(
                f"slot_depth must be in (0, head_height={self.head_height}), got {self.slot_depth}")

    @classmethod
    def paper(cls) -> ScrewSpec:
        """The paper's screw, radii corrected to 5.0 / 3.8 mm (SPEC "Decisions")."""
        return cls()

    @classmethod
    def iso_metric(cls, size: str, *, length: float | None = None) -> ScrewSpec:
        """An ISO metric coarse-thread slotted cheese-head screw, e.g. ``"M6"``.

        ``length`` defaults to twice the nominal diameter.
        """
        if not isinstance(size, str):
            raise TypeError(f"size must be a string such as 'M6', got {type(size).__name__}")
        key = size.strip().upper()
        if key not in ISO_CHEESE_HEAD:
            raise ValueError(f"size must be one of {sorted(ISO_CHEESE_HEAD, key=_m_key)}, "
                             f"got {size!r}")
        p, d, dk, k, n, t = ISO_CHEESE_HEAD[key]
        mm = 1e-3
        return cls(
            name=key, pitch=p * mm, major_radius=d / 2 * mm,
            minor_radius=(d / 2 - 0.61343 * p) * mm,
            length=(2 * d if length is None else length / mm) * mm,
            head_radius=dk / 2 * mm, head_height=k * mm, slot_width=n * mm, slot_depth=t * mm,
        )

    def replace(self, **changes) -> ScrewSpec:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def _m_key(s: str) -> int:
    return int(s[1:])
