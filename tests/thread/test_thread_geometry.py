"""ThreadGeometry: SI parameters, the paper screw, ISO sizes, tapped holes, validation."""

import math
import re

import pytest
from screwsim import ScrewSpec, ThreadGeometry, ThreadModel
from screwsim.screws import ISO_CHEESE_HEAD


def test_paper_screw_has_the_decided_size():
    g = ThreadGeometry.paper()
    assert (g.pitch, g.major_radius, g.minor_radius, g.length) == (1.30e-3, 5.0e-3, 3.8e-3, 20e-3)
    assert g.lead_per_radian == pytest.approx(1.30e-3 / (2 * math.pi), rel=1e-15)
    # sharp triangular profile: tan(alpha) = (p / 2) / (c1 - c2)
    assert g.flank_angle == pytest.approx(math.atan(0.65 / 1.2), rel=1e-15)
    assert g.flank_slope == pytest.approx(2 * 1.2 / 1.3, rel=1e-15)


@pytest.mark.parametrize("size", sorted(ISO_CHEESE_HEAD))
def test_iso_metric_sizes_come_from_the_screws_table(size):
    g = ThreadGeometry.iso_metric(size)
    spec = ScrewSpec.iso_metric(size)
    pitch_mm, d_mm = ISO_CHEESE_HEAD[size][:2]
    assert g.pitch == pytest.approx(pitch_mm * 1e-3, rel=1e-15)
    assert g.major_radius == pytest.approx(d_mm / 2 * 1e-3, rel=1e-15)
    assert (g.minor_radius, g.length, g.name) == (spec.minor_radius, spec.length, size)


def test_iso_metric_length_is_one_parameter_away():
    assert ThreadGeometry.iso_metric("m6", length=0.03).length == pytest.approx(0.03)


def test_default_hole_is_the_screw_scaled_by_1_07_with_its_depth():
    g = ThreadGeometry.paper()
    h = g.tapped_hole()
    assert (h.pitch, h.length) == (g.pitch, g.length)
    assert h.major_radius == pytest.approx(1.07 * g.major_radius, rel=1e-15)
    assert h.minor_radius == pytest.approx(1.07 * g.minor_radius, rel=1e-15)
    m = ThreadModel(g, hole_depth=0.012)
    assert m.hole == g.tapped_hole(depth=0.012) and m.hole_depth == 0.012


def test_hole_scale_and_depth_are_configurable():
    g = ThreadGeometry.paper()
    m = ThreadModel(g, g.tapped_hole(scale=1.05, depth=0.03))
    assert m.hole.major_radius == pytest.approx(1.05 * g.major_radius)
    assert m.hole_depth == 0.03
    assert ThreadModel(g, g.tapped_hole(depth=0.03), hole_depth=0.01).hole_depth == 0.01


def test_a_screw_spec_is_accepted_as_the_screw():
    assert ThreadModel(ScrewSpec.iso_metric("M8")).screw == ThreadGeometry.iso_metric("M8")


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("pitch", -1.0, "pitch must be a finite number in (0.0, inf], got -1.0"),
        ("pitch", math.nan, "pitch must be a finite number in (0.0, inf], got nan"),
        ("major_radius", 0.0, "major_radius must be a finite number in (0.0, inf], got 0.0"),
        ("length", math.inf, "length must be a finite number in (0.0, inf], got inf"),
        ("minor_radius", 6e-3, "minor_radius must be in (0, major_radius=0.005), got 0.006"),
        ("minor_radius", 0.0, "minor_radius must be in (0, major_radius=0.005), got 0.0"),
        ("minor_radius", 5e-3, "minor_radius must be in (0, major_radius=0.005), got 0.005"),
    ],
)
def test_bad_geometry_raises_naming_the_parameter(field, value, message):
    kw = {"pitch": 1.3e-3, "major_radius": 5e-3, "minor_radius": 3.8e-3, "length": 0.02}
    kw[field] = value
    with pytest.raises(ValueError, match=re.escape(message)):
        ThreadGeometry(**kw)


def test_non_numeric_geometry_is_a_type_error():
    with pytest.raises(TypeError, match="pitch must be a real number, got str"):
        ThreadGeometry(pitch="1", major_radius=5e-3, minor_radius=3.8e-3, length=0.02)


def test_unknown_iso_size_lists_the_known_ones():
    with pytest.raises(
        ValueError,
        match=re.escape(
            "size must be one of ['M3', 'M4', 'M5', 'M6', 'M8', 'M10', 'M12'], got 'M7'"
        ),
    ):
        ThreadGeometry.iso_metric("M7")


def test_tapped_hole_scale_must_exceed_one():
    with pytest.raises(
        ValueError, match=re.escape("scale must be a finite number in (1.0, inf], got 1.0")
    ):
        ThreadGeometry.paper().tapped_hole(scale=1.0)
