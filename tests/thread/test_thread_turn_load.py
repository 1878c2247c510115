"""The load over the engaged turns (thread/compliance.hpp) against the classical series-spring
model (screwsim.reference.turn_load: Sopwith's continuous solution)."""

import math

import numpy as np
import pytest
from screwsim import ThreadGeometry, ThreadModel
from screwsim.reference import turn_load as ref

TURNS = 6
SCREW = ThreadGeometry.paper()
# a tapped plate six pitches thick, the screw through it: six whole turns engaged
HOLE = SCREW.tapped_hole(depth=TURNS * SCREW.pitch)
# the model's first-turn share within this of the reference's (relative): the model's
# elements sit at N = 20 depths per pitch and its plate's faces cut the flanks (1.3 % more
# load on the first turn of the rigid model), the reference is continuous
SHARE_TOLERANCE = 0.05


def reference_shares(model: ThreadModel) -> np.ndarray:
    k_t = ref.turn_stiffness(stiffness=model.stiffness, major_radius=SCREW.major_radius,
                             hole_minor_radius=HOLE.minor_radius,
                             flank_angle=SCREW.flank_angle)
    c = ref.series_compliance(modulus=model.elastic_modulus, major_radius=SCREW.major_radius,
                              minor_radius=SCREW.minor_radius,
                              hole_major_radius=HOLE.major_radius,
                              hole_minor_radius=HOLE.minor_radius,
                              part_outer_radius=model.part_outer_radius)
    return ref.turn_shares(turns=TURNS, pitch=SCREW.pitch, turn_stiffness=k_t, compliance=c)


def classical_stiffness() -> float:
    """k (N/m^3) whose turn stiffness K_t gives K_t c p = CLASSICAL_RATIO with steel."""
    probe = ThreadModel(SCREW, HOLE, compliance=True)
    k_t = ref.CLASSICAL_RATIO / (probe.series_compliance * SCREW.pitch)
    per_k = ref.turn_stiffness(stiffness=1.0, major_radius=SCREW.major_radius,
                               hole_minor_radius=HOLE.minor_radius,
                               flank_angle=SCREW.flank_angle)
    return k_t / per_k


def shares(model: ThreadModel, pull: float = 10e-6, refine_pose=None) -> np.ndarray:
    """Shares of a concentric screw pulled ``pull`` out past the free play (bolt in tension)."""
    X = model.centred_pose(10.0, axial_offset=-(model.axial_free_play + pull))
    loads = model.turn_loads(X)
    assert loads.shape == (TURNS,)
    return loads / loads.sum()


def test_series_areas_are_the_stated_formulas():
    m = ThreadModel(SCREW, HOLE, compliance=True)
    d2, d3 = SCREW.major_radius + SCREW.minor_radius, 2 * SCREW.minor_radius
    assert m.shank_area == pytest.approx(math.pi / 4 * ((d2 + d3) / 2) ** 2, rel=1e-12)
    assert m.part_outer_radius == pytest.approx(1.6 * SCREW.major_radius, rel=1e-12)
    r2h = 0.5 * (HOLE.major_radius + HOLE.minor_radius)
    assert m.part_area == pytest.approx(math.pi * (m.part_outer_radius**2 - r2h**2), rel=1e-12)
    assert m.series_compliance == pytest.approx(
        1 / (210e9 * m.shank_area) + 1 / (210e9 * m.part_area), rel=1e-12)


@pytest.mark.parametrize("refine", [1, 8])
def test_classical_ratio_puts_a_third_on_the_first_of_six_turns(refine):
    m = ThreadModel(SCREW, HOLE, compliance=True, stiffness=classical_stiffness(),
                    sections=20, refine=refine)
    got, want = shares(m), reference_shares(m)
    assert want[0] == pytest.approx(1 / 3, abs=0.01)  # the classical share
    assert got[0] == pytest.approx(want[0], rel=SHARE_TOLERANCE)
    assert got[0] == pytest.approx(1 / 3, abs=0.02)
    # and the shares fall off from the loaded face as the reference's do
    assert np.all(np.diff(got) < 0)
    np.testing.assert_allclose(got, want, atol=0.015)


@pytest.mark.parametrize("stiffness", [1e10, 1e12, 1e13])
def test_first_turn_share_follows_the_reference_over_stiffness(stiffness):
    m = ThreadModel(SCREW, HOLE, compliance=True, stiffness=stiffness, sections=20)
    got, want = shares(m), reference_shares(m)
    assert got[0] == pytest.approx(want[0], rel=SHARE_TOLERANCE)


def test_pushed_in_loads_the_face_turn_most_as_well():
    m = ThreadModel(SCREW, HOLE, compliance=True, stiffness=classical_stiffness())
    X = m.centred_pose(10.0, axial_offset=m.axial_free_play + 10e-6)
    loads = m.turn_loads(X)
    assert np.all(loads < 0)  # the hole pushes the screw out
    got = loads / loads.sum()
    assert got[0] == pytest.approx(reference_shares(m)[0], rel=SHARE_TOLERANCE)


def test_rigid_switch_loads_every_turn_alike():
    m = ThreadModel(SCREW, HOLE, compliance=False, stiffness=classical_stiffness())
    got = shares(m)
    # alike to the plate faces' cut of the end turns' flanks (1.3 % here)
    np.testing.assert_allclose(got, 1 / TURNS, rtol=0.02)
    d = m.wrench_details(m.centred_pose(10.0, axial_offset=-(m.axial_free_play + 10e-6)))
    assert d.elastic_shift == 0.0


def test_rigid_switch_is_the_rigid_wrench_bit_for_bit_where_unloaded_and_close_where_soft():
    rigid = ThreadModel(SCREW, HOLE, compliance=False)
    soft = ThreadModel(SCREW, HOLE, compliance=True)
    X = rigid.centred_pose(10.0, axial_offset=-(rigid.axial_free_play + 10e-6))
    w0, w1 = rigid.wrench(X), soft.wrench(X)
    # the default k is ~3e4 times softer than the steel bars per pitch: the shift is tiny
    assert w1[2] == pytest.approx(w0[2], rel=2e-3)
    assert abs(w1[2]) < abs(w0[2])  # and it only relieves the loaded flanks
    free = rigid.centred_pose(10.0)
    np.testing.assert_array_equal(rigid.wrench(free), soft.wrench(free))


def test_compliance_settings_are_validated():
    with pytest.raises(ValueError, match="elastic_modulus"):
        ThreadModel(SCREW, HOLE, compliance=True, elastic_modulus=0.0)
    with pytest.raises(ValueError, match="part_outer_radius must be 0 or a finite number >"):
        ThreadModel(SCREW, HOLE, compliance=True, part_outer_radius=HOLE.major_radius)
    with pytest.raises(TypeError, match="compliance must be True or False"):
        ThreadModel(SCREW, HOLE, compliance=1)
