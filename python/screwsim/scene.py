"""The fastening scene: iiwa 14 + F/T sensor + slotted screwdriver + screw + substrate.

Built with :class:`mujoco.MjSpec` from ``models/iiwa14.xml`` and the parameters in
:class:`SceneConfig`. Frames (see NOTATION.md):

- {w} world = robot base frame, z up.
- {a} F/T sensor frame, site ``ft`` on the screwdriver's mounting face, z along the tool axis
  (away from the flange).
- {t} tool tip frame, site ``tip``: centre of the blade's bottom edge, same orientation as
  {a}: x along the blade width, y along the blade thickness, z out of the tip.
- {s} screw frame = the screw body's frame: on the axis at the shank's end, z towards the
  head, x along the slot (the drive direction).
- {h} hole frame, site ``hole``: centre of the hole's entry plane (the substrate's top face),
  z into the hole (world -z), x at ``hole_phase`` from world x (where the hole's helix starts).

Contact geometry for millimetre parts (MUJOCO-NOTES "Small parts and contact"):

- The slotted head is a base cylinder below the slot, a thin box forming the slot floor and
  two *convex* meshes, the D-shaped halves of the head on either side of the slot, so the slot
  is a real cavity (a mesh is collided as its convex hull, and each half is convex).
- The blade's bottom edges are capsules of radius ``edge_radius``; its faces are a box. The
  lowest point of the tilted blade is then a rounded corner, never a box corner.
- Collision filtering by bitmask: blade <-> head, blade <-> substrate, bearing spheres under
  the head <-> substrate. Arm links never collide.
- solimp width 0.1 mm (default 1 mm is half the slot width), solref time constant 2 dt
  (the smallest MuJoCo accepts), elliptic friction cone, Newton solver, no margin.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from . import _validate as v
from ._native import core as _core  # registers screwsim's MuJoCo plugins before compiling
from .screws import STEEL_DENSITY, ScrewSpec

# collision bitmasks
_BLADE, _HEAD, _BEARING = 1, 1, 2


def models_dir() -> Path:
    """Directory holding the package's MJCF files."""
    installed = importlib.resources.files("screwsim") / "models"
    if installed.is_dir():
        return Path(str(installed))
    return Path(__file__).resolve().parents[2] / "models"


#: The range of ToolSpec's fields by kind (the name's last word): a hand tool on an iiwa
#: (14 kg payload), parts from 0.1 mm to 0.5 m (m), radii from 1 um to 50 mm (m), masses from
#: 0.1 g to 5 kg; below these MuJoCo refuses the geoms or the inertias.
_TOOL_BOUNDS = {"width": (1e-4, 0.05), "thickness": (1e-4, 0.02), "length": (1e-4, 0.5),
                "radius": (1e-6, 0.05), "mass": (1e-4, 5.0), "height": (1e-4, 0.1)}


@dataclass(frozen=True)
class ToolSpec:
    """F/T sensor and flat-blade screwdriver (SI units).

    The sensor's facts are those of an ATI Mini45 (diameter 45 mm, height 15.7 mm,
    92 g), half its mass on each side of the measuring plane. The screwdriver is a
    plastic handle, a steel shaft and a flat blade; the default blade is the ISO 2380
    1.6 x 10 mm size for 2 mm slots (0.4 mm clearance, so the tilted tip can wedge about
    1 mm into the slot: (w - t / cos eta) / tan eta).

    The default length (flange to tip 0.30 m) balances the margins of joints 4 and 6 over the
    paper's workspace (a vertical tool 0.3 m in front of the base folds the elbow when the tool
    is short and bends the wrist when it is long; see docs/MODEL.md).

    Attributes:
        blade_width: width of the blade's bottom edge, along tool x (m).
        blade_thickness: blade thickness along tool y (m); must fit the slot.
        blade_length: height of the flat blade part (m).
        edge_radius: radius rounding the blade's bottom edges (m).
        shaft_radius, shaft_length: steel shaft (m).
        handle_radius, handle_length, handle_mass: handle (m, m, kg).
        sensor_radius, sensor_height, sensor_mass: F/T sensor body (m, m, kg).
    """

    blade_width: float = 10.0e-3
    blade_thickness: float = 1.60e-3
    blade_length: float = 8.0e-3
    edge_radius: float = 5.0e-5
    shaft_radius: float = 3.0e-3
    shaft_length: float = 0.180
    handle_radius: float = 0.0125
    handle_length: float = 0.100
    handle_mass: float = 0.060
    sensor_radius: float = 0.0225
    sensor_height: float = 0.0157
    sensor_mass: float = 0.092

    def __post_init__(self):
        for f in dataclasses.fields(self):
            low, high = _TOOL_BOUNDS[f.name.rsplit("_", 1)[-1]]
            v.real(f.name, getattr(self, f.name), low=low, high=high)
        if not 2 * self.edge_radius < self.blade_thickness:
            raise ValueError(f"edge_radius must be less than blade_thickness/2 = "
                             f"{self.blade_thickness / 2}, got {self.edge_radius}")
        if not self.shaft_radius * 2 >= self.blade_thickness:
            raise ValueError("shaft_radius must be at least blade_thickness/2")

    @property
    def tip_offset(self) -> float:
        """Distance from the sensor frame {a} to the tip along the tool axis (m)."""
        return self.handle_length + self.shaft_length + self.blade_length


@dataclass(frozen=True)
class SceneConfig:
    """Parameters of one fastening scene (SI units).

    Attributes:
        screw: the screw's geometry.
        tool: sensor and screwdriver.
        head_position: centre of the screw head's top face in {w} (m).
        drive_angle: angle of the slot about the screw axis, from world x (rad).
        hole_phase: angle of the tapped hole's thread about its axis, from world x (rad): the
            hole frame {h} is turned by it, so the helix starts there. With ``drive_angle`` it
            sets how deep the screw sits (:func:`thread_placement`); trials draw it per seed,
            so the premount gap says nothing about the slot's angle.
        premount_gap: requested gap between the head's underside and the substrate (m) at the
            start (the nominal set-up the robot is told). The screw is placed on its thread,
            centred in the free play, so the actual gap (:attr:`Scene.premount_gap`) differs
            from it by at most half a pitch.
        tilt: tool tilt eta about the tool's y axis for the initial posture (rad), [0, pi/4].
        timestep: physics time step (s), in [1e-5, control_period]; control_period must be an
            integer multiple of it.
        control_period: controller period (s); the paper's controllers run at 1 kHz.
        contact_friction: Coulomb friction between blade, head and substrate (applied by the
            screwsim.friction plugin, regularized below ``friction_velocity_eps``).
        bearing_friction: Coulomb friction between the head's underside and the substrate,
            resisting the screw's turn (applied by the screwsim.thread plugin, implicitly:
            it sticks under the clamp load).
        friction_velocity_eps: slip speed below which the tool's friction is viscous (m/s).
        thread_stiffness: the thread model's k (N/m^3), see docs/THREAD_MODEL.md.
        thread_friction: Coulomb friction of the flanks (lubricated steel: 0.15).
        spin_slip_velocity: contact speed below which the thread's and the bearing's
            friction of the screw's turn is viscous (m/s); a load below their capacity creeps
            at most this speed at the contact.
        thread_sections: sections N of the thread model.
        thread_refine: the thread model's refinement K (``ThreadModel(refine=...)``; 1: plain
            sections).
        thread_compliance: the thread's load over the engaged turns from the axial compliance
            of the screw's core and of the tapped part (steel, ``ThreadModel(compliance=...)``,
            docs/THREAD_MODEL.md, "Load over the turns"); False (default): rigid, every turn
            alike. At the scene's thread stiffness the compliance changes the first of six
            turns' share by less than 0.001 (0.169 either way: the flanks, not the steel, are
            the soft part) and doubles the thread wrench's cost, so it is off unless a study
            asks for it.
        hole_scale: hole radii / screw radii (paper: 1.07).
        hole_depth: threaded depth of the hole (m), from the screw's length to 0.1 m more;
            default: the screw length + 5 mm.
        screw_damping: viscous damping of the screw's translations relative to the substrate
            (N s/m), integrated implicitly; it keeps the explicit thread stiffness stable at
            the 0.5 ms step (see docs/MODEL.md).
        screw_tilt_damping: the same for the screw's tilt (N m s/rad): the thread's tilt
            stiffness on the screw's ~1e-6 kg m^2 is explicit too, and stiffens when a blade's
            impact loads the thread sideways.
    """

    screw: ScrewSpec = field(default_factory=ScrewSpec.paper)
    tool: ToolSpec = field(default_factory=ToolSpec)
    head_position: tuple[float, float, float] = (0.3, 0.0, 0.4)
    drive_angle: float = 0.0
    hole_phase: float = 0.0
    premount_gap: float = 3.0e-3
    tilt: float = math.pi / 10
    timestep: float = 5.0e-4
    control_period: float = 1.0e-3
    contact_friction: float = 0.3
    bearing_friction: float = 0.15
    friction_velocity_eps: float = 1.0e-4
    thread_stiffness: float = 1.0e10
    thread_friction: float = 0.15
    spin_slip_velocity: float = 1.0e-6
    thread_sections: int = 20
    thread_refine: int = 1
    thread_compliance: bool = False
    hole_scale: float = 1.07
    hole_depth: float | None = None
    screw_damping: float = 200.0
    screw_tilt_damping: float = 0.05

    def __post_init__(self):
        if not isinstance(self.screw, ScrewSpec):
            raise TypeError(f"screw must be a ScrewSpec, got {type(self.screw).__name__}")
        if not isinstance(self.tool, ToolSpec):
            raise TypeError(f"tool must be a ToolSpec, got {type(self.tool).__name__}")
        object.__setattr__(self, "head_position",
                           tuple(v.vector("head_position", self.head_position, 3)))
        v.real("drive_angle", self.drive_angle, low=-1e3, high=1e3)
        v.real("hole_phase", self.hole_phase, low=-1e3, high=1e3)
        v.real("premount_gap", self.premount_gap, low=0.0, high=self.screw.length,
               where=f"[0, screw.length={self.screw.length}]")
        v.real("tilt", self.tilt, low=0.0, high=math.pi / 4)
        v.real("control_period", self.control_period, low=1e-4, high=0.01)
        # below 10 us a second of simulation takes hours: no physics here needs it
        v.real("timestep", self.timestep, low=1e-5, high=self.control_period,
               where=f"[1e-05, control_period={self.control_period}]")
        ratio = self.control_period / self.timestep
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(f"timestep must divide control_period={self.control_period} "
                             f"an integer number of times, got {self.timestep}")
        v.real("contact_friction", self.contact_friction, low=0.0, high=2.0)
        v.real("bearing_friction", self.bearing_friction, low=0.0, high=2.0)
        v.real("friction_velocity_eps", self.friction_velocity_eps, low=1e-7, high=0.1)
        if self.tool.blade_thickness >= self.screw.slot_width:
            raise ValueError(f"tool.blade_thickness must be less than screw.slot_width="
                             f"{self.screw.slot_width}, got {self.tool.blade_thickness}: the "
                             "tool does not fit this screw's size (set a thinner "
                             "tool.blade_thickness, or a screw with a wider slot)")
        # beyond 1e14 N/m^3 the explicit thread diverges at the default step (a labelled
        # failure); 1e16 is the most a trial accepts
        v.real("thread_stiffness", self.thread_stiffness, low=0.0, low_open=True, high=1e16)
        v.real("thread_friction", self.thread_friction, low=0.0, high=2.0)
        v.real("spin_slip_velocity", self.spin_slip_velocity, low=1e-9, high=1e-3)
        v.integer("thread_sections", self.thread_sections, low=4, high=4096)
        v.integer("thread_refine", self.thread_refine, low=1, high=64)
        v.boolean("thread_compliance", self.thread_compliance)
        v.real("hole_scale", self.hole_scale, low=1.0, low_open=True, high=1.2)
        if self.hole_depth is not None:
            v.real("hole_depth", self.hole_depth, low=self.screw.length,
                   high=self.screw.length + 0.1,
                   where=f"[screw.length, screw.length + 0.1] = [{self.screw.length}, "
                         f"{self.screw.length + 0.1}]")
        v.real("screw_damping", self.screw_damping, low=0.0, high=1e6)
        v.real("screw_tilt_damping", self.screw_tilt_damping, low=0.0, high=1e3)

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return int(round(self.control_period / self.timestep))

    def replace(self, **changes) -> SceneConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


@dataclass
class Scene:
    """A compiled scene: the spec, model and a data, plus the config it was built from."""

    config: SceneConfig
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    data: mujoco.MjData

    def to_xml(self) -> str:
        """The scene as MJCF text (e.g. to open it in MuJoCo's viewer)."""
        return self.spec.to_xml()

    def without_thread(self) -> mujoco.MjModel:
        """The same scene compiled without the screw's thread plugin (the screw then hangs on
        nothing but its contacts): the scene's own physics, for comparing the thread's cost
        with one bare ``mj_step``. Changes this scene's spec; build a fresh scene for it."""
        self.spec.body("screw").plugin.active = False
        for pl in list(self.spec.plugins):
            if pl.name == "thread":
                self.spec.delete(pl)
        return self.spec.compile()

    @property
    def premount_gap(self) -> float:
        """The actual gap under the head at the start (m), see :func:`thread_placement`."""
        return thread_placement(self.config)[1]

    @property
    def head_top_world(self) -> np.ndarray:
        """Ground truth: centre of the head's top face in {w} (for scoring, never control)."""
        return np.array(self.config.head_position)


def _contact(geom, cfg: SceneConfig, friction: float, condim: int = 1):
    """Contact parameters for millimetre parts. condim 1 (frictionless in MuJoCo) marks a
    contact whose Coulomb friction the screwsim.friction plugin applies (see plugins.hpp)."""
    geom.condim = condim
    geom.friction = [friction, 0.005, 0.0001]
    geom.solref = [2.0 * cfg.timestep, 1.0]
    geom.solimp = [0.95, 0.99, 1.0e-4, 0.5, 2.0]
    geom.margin = 0.0
    geom.gap = 0.0


def _no_contact(geom):
    geom.contype = 0
    geom.conaffinity = 0


def _add_tool(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    tool = cfg.tool
    link7 = spec.body("link7")
    flange_z = 0.045
    G = mujoco.mjtGeom
    # F/T sensor, flange side (its own weight is on the robot's side of the measuring plane)
    sensor = link7.add_body(name="ft_sensor", pos=[0, 0, flange_z])
    g = sensor.add_geom(name="ft_sensor_vis", type=G.mjGEOM_CYLINDER,
                        size=[tool.sensor_radius, tool.sensor_height / 4],
                        pos=[0, 0, tool.sensor_height / 4], mass=tool.sensor_mass / 2,
                        rgba=[0.6, 0.6, 0.65, 1], group=1)
    _no_contact(g)
    # screwdriver: rigidly attached below the measuring plane; sensor site {a} on its face
    sd = sensor.add_body(name="screwdriver", pos=[0, 0, tool.sensor_height / 2])
    sd.add_site(name="ft", pos=[0, 0, 0], size=[0.004, 0, 0], group=4)
    g = sd.add_geom(name="ft_plate_vis", type=G.mjGEOM_CYLINDER,
                    size=[tool.sensor_radius, tool.sensor_height / 4],
                    pos=[0, 0, tool.sensor_height / 4], mass=tool.sensor_mass / 2,
                    rgba=[0.55, 0.55, 0.6, 1], group=1)
    _no_contact(g)
    z0 = tool.sensor_height / 2
    g = sd.add_geom(name="handle_vis", type=G.mjGEOM_CYLINDER,
                    size=[tool.handle_radius, (tool.handle_length - z0) / 2],
                    pos=[0, 0, (tool.handle_length + z0) / 2], mass=tool.handle_mass,
                    rgba=[0.85, 0.1, 0.1, 1], group=1)
    _no_contact(g)
    z1 = tool.handle_length + tool.shaft_length
    g = sd.add_geom(name="shaft_vis", type=G.mjGEOM_CYLINDER,
                    size=[tool.shaft_radius, tool.shaft_length / 2],
                    pos=[0, 0, tool.handle_length + tool.shaft_length / 2],
                    density=STEEL_DENSITY, rgba=[0.75, 0.75, 0.78, 1], group=1)
    _no_contact(g)
    tip_z = tool.tip_offset
    w, t, L, r = tool.blade_width, tool.blade_thickness, tool.blade_length, tool.edge_radius
    # blade faces: a box from the shaft to the edge capsules' axes
    # (10 um thinner than the edges: at the bottom the edge capsules alone touch a wall, not
    # the box as well, which would double those contacts)
    g = sd.add_geom(name="blade", type=G.mjGEOM_BOX,
                    size=[w / 2 - r, t / 2 - 10e-6, (L - r) / 2], pos=[0, 0, z1 + (L - r) / 2],
                    density=STEEL_DENSITY, rgba=[0.7, 0.7, 0.75, 1], group=2)
    g.contype, g.conaffinity = _BLADE, 0
    _contact(g, cfg, cfg.contact_friction)
    for side, y in (("p", t / 2 - r), ("n", -(t / 2 - r))):
        g = sd.add_geom(name=f"blade_edge_{side}", type=G.mjGEOM_CAPSULE,
                        fromto=[-(w / 2 - r), y, tip_z - r, w / 2 - r, y, tip_z - r],
                        size=[r, 0, 0], density=0.0, rgba=[0.3, 0.3, 0.9, 1], group=2)
        g.contype, g.conaffinity = _BLADE, 0
        _contact(g, cfg, cfg.contact_friction)
    sd.add_site(name="tip", pos=[0, 0, tip_z], size=[0.0005, 0, 0], group=4)
    # the blade corner that leads when the tool is tilted (paper's tip point c)
    sd.add_site(name="tip_corner", pos=[w / 2 - r, 0, tip_z], size=[0.0004, 0, 0], group=4)


def _d_half_vertices(R: float, half_w: float, z0: float, z1: float, sign: float, n: int = 48):
    """Vertices of the convex D-shaped half of the head: {x^2+y^2 <= R^2, sign*y >= half_w}."""
    a0 = math.asin(half_w / R)
    angles = np.linspace(a0, math.pi - a0, n)
    pts = [(R * math.cos(a), sign * R * math.sin(a)) for a in angles]
    verts = []
    for z in (z0, z1):
        for x, y in pts:
            verts += [x, y, z]
    return verts


def thread_placement(cfg: SceneConfig) -> tuple[float, float]:
    """Where the screw sits on its thread at the start: (turns, gap).

    The screw is concentric with the hole, centred in the thread's free play (no contact), with
    its slot at ``cfg.drive_angle`` from world x. The hole frame is {h} = Rz(hole_phase) Rx(pi)
    in {w}, and in the thread model's frames the screw sits at
    ``X_hs = ThreadModel.centred_pose(turns)``, which turns it by ``R_WS = Rz(hole_phase - 2 pi
    turns)``; so ``turns = n - (drive_angle - hole_phase) / 2 pi`` for the integer n that
    brings the head's underside closest to ``premount_gap`` above the substrate. ``gap`` is
    the resulting gap (m).
    """
    sc = cfg.screw
    depth_wanted = sc.length - cfg.premount_gap
    rel = (cfg.drive_angle - cfg.hole_phase) / (2 * math.pi)
    n = round(depth_wanted / sc.pitch + rel)
    turns = n - rel
    if turns * sc.pitch > sc.length:  # never deeper than the shank
        turns -= 1.0
    return turns, sc.length - turns * sc.pitch


def _hole_depth(cfg: SceneConfig) -> float:
    return cfg.screw.length + 5e-3 if cfg.hole_depth is None else cfg.hole_depth


def _add_screw(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    sc = cfg.screw
    G = mujoco.mjtGeom
    head_top = np.array(cfg.head_position)
    z_axis_len = sc.length + sc.head_height
    origin = head_top - np.array([0, 0, z_axis_len])
    c, s = math.cos(cfg.drive_angle / 2), math.sin(cfg.drive_angle / 2)
    screw = spec.worldbody.add_body(name="screw", pos=origin.tolist(), quat=[c, 0, 0, s])
    screw.add_freejoint(name="screw_free")
    spec.activate_plugin(_core.THREAD_PLUGIN)
    hole = cfg.hole_scale
    plugin = spec.add_plugin(name="thread", plugin_name=_core.THREAD_PLUGIN, active=True)
    plugin.config = {
        "pitch": repr(sc.pitch), "major_radius": repr(sc.major_radius),
        "minor_radius": repr(sc.minor_radius), "length": repr(sc.length),
        "hole_major_radius": repr(hole * sc.major_radius),
        "hole_minor_radius": repr(hole * sc.minor_radius),
        "hole_depth": repr(_hole_depth(cfg)), "stiffness": repr(cfg.thread_stiffness),
        "friction": repr(cfg.thread_friction), "sections": str(cfg.thread_sections),
        "refine": str(cfg.thread_refine), "hole_site": "hole",
        "bearing_friction": repr(cfg.bearing_friction),
        "slip_velocity": repr(cfg.spin_slip_velocity),
        "compliance": "1" if cfg.thread_compliance else "0",
    }
    screw.plugin.name = "thread"
    screw.plugin.active = True
    r_shank = 0.5 * (sc.major_radius + sc.minor_radius)
    g = screw.add_geom(name="shank_vis", type=G.mjGEOM_CYLINDER, size=[r_shank, sc.length / 2],
                       pos=[0, 0, sc.length / 2], density=sc.density,
                       rgba=[0.8, 0.8, 0.82, 1], group=1)
    _no_contact(g)
    z_floor = sc.length + sc.head_height - sc.slot_depth
    # the base cylinder stops 20 um under the slot floor, so a blade on the floor touches the
    # floor box only (one line contact, not a second one with the cylinder's top)
    base_h = z_floor - sc.length - 20e-6
    g = screw.add_geom(name="head_base", type=G.mjGEOM_CYLINDER, size=[sc.head_radius, base_h / 2],
                       pos=[0, 0, sc.length + base_h / 2], density=sc.density,
                       rgba=[0.8, 0.8, 0.82, 1], group=2)
    g.contype, g.conaffinity = 0, _HEAD
    _contact(g, cfg, cfg.contact_friction)
    floor_t = min(0.5e-3, base_h / 2) + 20e-6
    half_len = math.sqrt(sc.head_radius**2 - (sc.slot_width / 2) ** 2)
    g = screw.add_geom(name="slot_floor", type=G.mjGEOM_BOX,
                       size=[half_len, sc.slot_width / 2, floor_t / 2],
                       pos=[0, 0, z_floor - floor_t / 2], density=0.0,
                       rgba=[0.5, 0.5, 0.52, 1], group=2)
    g.contype, g.conaffinity = 0, _HEAD
    _contact(g, cfg, cfg.contact_friction)
    for side, sign in (("p", 1.0), ("n", -1.0)):
        mesh = spec.add_mesh(name=f"head_half_{side}")
        mesh.uservert = _d_half_vertices(sc.head_radius, sc.slot_width / 2, z_floor,
                                         sc.length + sc.head_height, sign)
        g = screw.add_geom(name=f"head_half_{side}", type=G.mjGEOM_MESH,
                           meshname=f"head_half_{side}", density=sc.density,
                           rgba=[0.82, 0.82, 0.85, 1], group=2)
        g.contype, g.conaffinity = 0, _HEAD
        _contact(g, cfg, cfg.contact_friction)
    # bearing: 8 small spheres under the head on the effective friction radius of the
    # annulus between the clearance hole and the head: r_b = 2/3 (R^3 - r^3) / (R^2 - r^2)
    R, r_in = sc.head_radius, min(1.07 * sc.major_radius, 0.95 * sc.head_radius)
    r_b = 2.0 / 3.0 * (R**3 - r_in**3) / (R**2 - r_in**2)
    r_sph = min(0.3e-3, 0.25 * (R - r_in))
    for i in range(8):
        a = 2 * math.pi * i / 8
        g = screw.add_geom(name=f"bearing_{i}", type=G.mjGEOM_SPHERE, size=[r_sph, 0, 0],
                           pos=[r_b * math.cos(a), r_b * math.sin(a), sc.length + r_sph],
                           density=0.0, rgba=[0.4, 0.4, 0.4, 1], group=3)
        g.contype, g.conaffinity = _BEARING, 0
        # frictionless in MuJoCo and for screwsim.friction (the higher priority gives the
        # contact the bearing's zero, not the substrate's): screwsim.thread applies the
        # bearing's friction on the screw's turn, Coulomb and implicit
        _contact(g, cfg, 0.0)
        # the bearing is the joint's stiffest part: its contact time constant is fixed (not
        # 2 dt), so the clamp's stiffness, and with it the snug-to-target angle, is the same
        # at every step up to 0.5 ms
        g.solref = [max(2.0 * cfg.timestep, 1.0e-3), 1.0]
        g.priority = 1
    screw.add_site(name="screw_head", pos=[0, 0, z_axis_len], size=[0.0005, 0, 0], group=4)


def _add_substrate(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    sc = cfg.screw
    G = mujoco.mjtGeom
    _turns, gap = thread_placement(cfg)
    top = cfg.head_position[2] - sc.head_height - gap
    hx = max(0.03, 3 * sc.head_radius)
    hz = max(0.015, 0.6 * _hole_depth(cfg))
    x, y = cfg.head_position[0], cfg.head_position[1]
    g = spec.worldbody.add_geom(name="substrate", type=G.mjGEOM_BOX, size=[hx, hx, hz],
                                pos=[x, y, top - hz], rgba=[0.45, 0.55, 0.65, 1], group=2)
    g.contype, g.conaffinity = 0, _BLADE | _BEARING
    _contact(g, cfg, cfg.contact_friction)
    g = spec.worldbody.add_geom(name="hole_vis", type=G.mjGEOM_CYLINDER,
                                size=[cfg.hole_scale * sc.major_radius, 1e-5],
                                pos=[x, y, top + 1e-5],
                                rgba=[0.1, 0.1, 0.1, 1], group=1)
    _no_contact(g)
    # {h}: z into the hole (world -z), x at hole_phase from world x: Rz(hole_phase) Rx(pi)
    c, s = math.cos(cfg.hole_phase / 2), math.sin(cfg.hole_phase / 2)
    spec.worldbody.add_site(name="hole", pos=[x, y, top], quat=[0, c, s, 0],
                            size=[0.001, 0, 0], group=4)


def _add_world(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    G = mujoco.mjtGeom
    spec.worldbody.add_light(name="key", pos=[0.6, -0.6, 1.8], dir=[-0.3, 0.3, -1])
    g = spec.worldbody.add_geom(name="floor", type=G.mjGEOM_PLANE, size=[1.5, 1.5, 0.05],
                                rgba=[0.93, 0.93, 0.93, 1], group=1)
    _no_contact(g)
    hp = np.array(cfg.head_position)
    spec.worldbody.add_camera(name="closeup", pos=(hp + [0.0, -0.07, 0.05]).tolist(),
                              xyaxes=[1, 0, 0, 0, 0.58, 0.81])
    spec.worldbody.add_camera(name="overview", pos=[1.6, -1.3, 1.1],
                              xyaxes=[0.63, 0.78, 0, -0.3, 0.24, 0.92])


def _add_sensors(spec: mujoco.MjSpec) -> None:
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    spec.add_sensor(name="ft_force", type=S.mjSENS_FORCE, objtype=O.mjOBJ_SITE, objname="ft")
    spec.add_sensor(name="ft_torque", type=S.mjSENS_TORQUE, objtype=O.mjOBJ_SITE, objname="ft")


def build_scene(config: SceneConfig | None = None, **overrides) -> Scene:
    """Build and compile the fastening scene.

    Args:
        config: a :class:`SceneConfig` (default: the paper's setup).
        **overrides: fields of :class:`SceneConfig` to change, e.g. ``drive_angle=0.3``.

    Returns:
        A :class:`Scene` with a fresh ``MjData`` at the model's reference configuration.
    """
    cfg = SceneConfig() if config is None else config
    if not isinstance(cfg, SceneConfig):
        raise TypeError(f"config must be a SceneConfig or None, got {type(cfg).__name__}")
    if overrides:
        unknown = set(overrides) - {f.name for f in dataclasses.fields(SceneConfig)}
        if unknown:
            raise ValueError(f"unknown scene parameter(s) {sorted(unknown)}; valid: "
                             f"{[f.name for f in dataclasses.fields(SceneConfig)]}")
        cfg = cfg.replace(**overrides)
    spec = mujoco.MjSpec.from_file(str(models_dir() / "iiwa14.xml"))
    spec.modelname = "screwsim"
    o = spec.option
    o.timestep = cfg.timestep
    o.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    o.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    o.solver = mujoco.mjtSolver.mjSOL_NEWTON
    o.iterations = 50
    o.tolerance = 1e-10
    o.ls_iterations = 20
    o.impratio = 10.0
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    _add_world(spec, cfg)
    _add_tool(spec, cfg)
    _add_screw(spec, cfg)
    _add_substrate(spec, cfg)
    _add_sensors(spec)
    spec.activate_plugin(_core.FRICTION_PLUGIN)
    plugin = spec.add_plugin(name="contact_friction", plugin_name=_core.FRICTION_PLUGIN,
                             active=True)
    plugin.config = {"velocity_eps": repr(cfg.friction_velocity_eps), "stability": "0.5",
                     "tool_body": "screwdriver"}
    model = spec.compile()
    _set_screw_damping(model, cfg)
    data = mujoco.MjData(model)
    return Scene(config=cfg, spec=spec, model=model, data=data)


def _set_screw_damping(model: mujoco.MjModel, cfg: SceneConfig) -> None:
    """Viscous damping of the screw against the substrate, per dof of its free joint (MJCF has
    one damping per joint): translations ``screw_damping``, tilts ``screw_tilt_damping``, none
    on the turn about its axis."""
    dof = model.joint("screw_free").dofadr[0]
    model.dof_damping[dof:dof + 3] = cfg.screw_damping
    model.dof_damping[dof + 3:dof + 5] = cfg.screw_tilt_damping
    model.dof_damping[dof + 5] = 0.0
