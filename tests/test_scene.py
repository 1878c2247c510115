"""The scene: model facts from SPEC, geometry of the parts, validation of parameters."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import screwsim
from screwsim import SceneConfig, ScrewSpec, ToolSpec, build_scene

# SPEC.md, "The iiwa 14": mass, joint limit, torque limit per link/joint
SPEC_MASSES = [5.76, 6.35, 3.5, 3.5, 3.5, 1.8, 1.2]
SPEC_LIMITS = [2.96706, 2.0944, 2.96706, 2.0944, 2.96706, 2.0944, 3.05433]
SPEC_TORQUES = [320, 320, 176, 176, 110, 40, 40]


def test_arm_masses_joint_limits_and_torque_limits_match_spec():
    m = build_scene().model
    for i in range(7):
        assert m.body(f"link{i + 1}").mass[0] == pytest.approx(SPEC_MASSES[i], abs=1e-12)
        j = m.joint(f"j{i + 1}")
        np.testing.assert_allclose(j.range, [-SPEC_LIMITS[i], SPEC_LIMITS[i]], atol=1e-12)
        assert j.limited[0] == 1
        a = m.actuator(f"m{i + 1}")
        np.testing.assert_allclose(a.ctrlrange, [-SPEC_TORQUES[i], SPEC_TORQUES[i]], atol=1e-12)
        assert a.ctrllimited[0] == 1
        assert a.trntype[0] == mujoco.mjtTrn.mjTRN_JOINT and a.gear[0] == 1.0


def test_arm_at_zero_is_a_column_1306_mm_tall_to_the_flange():
    m = build_scene().model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.site("flange").xpos, [0.0, 0.0, 1.306], atol=1e-12)


def test_arm_links_do_not_collide():
    m = build_scene().model
    for i in range(m.ngeom):
        body = m.body(m.geom_bodyid[i]).name
        if body.startswith("link"):
            assert m.geom_contype[i] == 0 and m.geom_conaffinity[i] == 0


def test_screw_is_a_free_body_with_a_slot_cavity():
    scene = build_scene(drive_angle=0.4)
    m, d = scene.model, scene.data
    mujoco.mj_forward(m, d)
    jnt = m.body("screw").jntadr[0]
    assert m.jnt_type[jnt] == mujoco.mjtJoint.mjJNT_FREE
    sc = scene.config.screw
    # probe the head along a line across the slot, 1 mm under the top face: a ray from above
    # hits the floor inside the slot and the top outside it
    top = scene.config.head_position[2]
    c, s = math.cos(0.4), math.sin(0.4)
    across = np.array([-s, c, 0.0])  # perpendicular to the slot
    geomid = np.zeros(1, np.int32)
    for offset, expect_depth in [(0.0, sc.slot_depth), (0.9 * sc.slot_width / 2, sc.slot_depth),
                                 (1.2 * sc.slot_width / 2, 0.0), (0.5 * sc.head_radius, 0.0)]:
        start = np.array(scene.config.head_position) + offset * across + [0, 0, 0.01]
        dist = mujoco.mj_ray(m, d, start, np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid)
        assert top - (start[2] - dist) == pytest.approx(expect_depth, abs=1e-7)


def test_blade_fits_the_slot_with_a_small_clearance():
    cfg = SceneConfig()
    clearance = cfg.screw.slot_width - cfg.tool.blade_thickness
    assert 0 < clearance <= 0.5e-3
    m = build_scene().model
    g = m.geom("blade")
    assert 2 * g.size[1] == pytest.approx(cfg.tool.blade_thickness - 20e-6)
    edge = m.geom("blade_edge_p")
    # the edge capsules make the blade's full thickness at its bottom
    assert 2 * (abs(m.geom_pos[edge.id][1]) + edge.size[0]) == pytest.approx(cfg.tool.blade_thickness)


def test_tool_tip_is_at_the_documented_offset_from_the_sensor():
    m = build_scene().model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    R = d.site("ft").xmat.reshape(3, 3)
    offset = R.T @ (d.site("tip").xpos - d.site("ft").xpos)
    np.testing.assert_allclose(offset, [0, 0, ToolSpec().tip_offset], atol=1e-12)


def test_drive_angle_rotates_the_slot_about_the_screw_axis():
    for angle in (0.0, 1.0, -2.5):
        scene = build_scene(drive_angle=angle)
        mujoco.mj_forward(scene.model, scene.data)
        R = scene.data.body("screw").xmat.reshape(3, 3)
        np.testing.assert_allclose(R[:, 0], [math.cos(angle), math.sin(angle), 0], atol=1e-12)
        np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-12)


def test_iso_metric_sizes_are_one_parameter_away():
    from screwsim.screws import ISO_CHEESE_HEAD

    for size in ("M3", "M4", "M5", "M6", "M8", "M10", "M12"):
        screw = ScrewSpec.iso_metric(size)
        scene = build_scene(screw=screw, tool=ToolSpec(blade_thickness=0.8 * screw.slot_width,
                                                       blade_width=1.2 * screw.head_radius))
        m = scene.model
        p, d, dk, k, n, t = (x * 1e-3 for x in ISO_CHEESE_HEAD[size])
        # the compiled geometry is the standard's: head diameter, slot width, thread pitch
        assert m.geom("head_base").size[0] == pytest.approx(dk / 2)
        assert m.geom("slot_floor").size[1] == pytest.approx(n / 2)
        assert screw.pitch == pytest.approx(p) and screw.major_radius == pytest.approx(d / 2)
        # its mass: steel cylinders of the head (less its slot) and the shank at the thread's
        # mean radius (an independent estimate; the model's shank is that cylinder too)
        r_shank = 0.5 * (screw.major_radius + screw.minor_radius)
        volume = math.pi * (dk / 2) ** 2 * k - n * dk * t + math.pi * r_shank**2 * 2 * d
        assert m.body("screw").mass[0] == pytest.approx(7850.0 * volume, rel=0.1)
    assert ScrewSpec.iso_metric("M6").pitch == pytest.approx(1.0e-3)
    assert ScrewSpec.iso_metric("m10").minor_radius == pytest.approx(5e-3 - 0.61343 * 1.5e-3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"screw": dict(head_radius=-0.008)}, "head_radius must be a finite number in [0.00075, 0.1]"),
        ({"screw": dict(pitch=float("nan"))}, "pitch must be a finite number in [0.0001, 0.01]"),
        ({"screw": dict(slot_width=0.02)}, "slot_width must be less than the head diameter"),
        ({"screw": dict(slot_depth=0.01)}, "slot_depth must be in (0, head_height"),
        ({"screw": dict(minor_radius=0.006)}, "minor_radius must be in (0, major_radius"),
        ({"head_position": (0.3, float("inf"), 0.4)}, "head_position must be finite"),
        ({"head_position": (0.3, 0.4)}, "head_position must have shape (3,)"),
        ({"drive_angle": float("nan")}, "drive_angle must be a finite number"),
        ({"timestep": 0.0}, "timestep must be a finite number in [1e-05, control_period=0.001]"),
        ({"timestep": -1e-3}, "timestep must be a finite number in [1e-05, control_period=0.001]"),
        ({"timestep": 3e-4}, "timestep must divide control_period"),
        ({"tilt": 1.0}, "tilt must be a finite number in [0.0, 0.7853981633974483]"),
        ({"tool": dict(blade_thickness=0.0021)}, "tool.blade_thickness must be less than"),
        ({"tool": dict(edge_radius=-1.0)}, "edge_radius must be a finite number in [1e-06, 0.05]"),
    ],
)
def test_bad_scene_parameters_raise_value_error_naming_the_parameter(kwargs, message):
    with pytest.raises(ValueError) as err:
        if "screw" in kwargs:
            SceneConfig(screw=ScrewSpec(**kwargs["screw"]))
        elif "tool" in kwargs:
            SceneConfig(tool=ToolSpec(**kwargs["tool"]))
        else:
            build_scene(**kwargs)
    assert message in str(err.value)


def test_unknown_scene_parameter_lists_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown scene parameter\(s\) \['drive'\]; valid:"):
        build_scene(drive=1.0)


def test_wrong_types_raise_type_error():
    with pytest.raises(TypeError, match="drive_angle must be a real number, got str"):
        build_scene(drive_angle="0")
    with pytest.raises(TypeError, match="screw must be a ScrewSpec"):
        SceneConfig(screw="M6")
    with pytest.raises(ValueError, match=r"size must be one of \['M3', 'M4'"):
        ScrewSpec.iso_metric("M7")


def test_scene_exports_mjcf_that_mujoco_loads_back():
    scene = build_scene()
    xml = scene.to_xml()
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.nbody == scene.model.nbody and m.ngeom == scene.model.ngeom
    assert screwsim.__version__
