"""Videos of trials: the recorded states rendered off-screen into an MP4.

    result = screwsim.run_trial(seed=3, task="hold", record_states=33)   # ~30 states per s
    info = write_video(result.states, "hold.mp4")     # close-up of the screw head
    frames = list(render_frames(result.states, camera="overview"))  # (H, W, 3) uint8 each

One frame per recorded state (:class:`screwsim.trial.TrialStates`), the phase's name and the
simulated time drawn into its top-left corner with Pillow's built-in font (no system fonts).
The MP4 (H.264, yuv420p) is written by imageio-ffmpeg, whose wheel ships its own ffmpeg.

Rendering backend: ``mujoco.Renderer`` needs an OpenGL context. MuJoCo picks it from
``MUJOCO_GL`` when ``mujoco`` is first imported. If ``MUJOCO_GL`` is ``egl`` or ``osmesa``,
that is used; otherwise, on a Linux machine without a display (no ``DISPLAY`` or
``WAYLAND_DISPLAY``), this module makes the renderer's context with EGL itself (Mesa's
llvmpipe serves EGL without a GPU: Debian packages ``libegl1 libegl-mesa0 libgl1
libopengl0``), so a video can be rendered headless whatever the import order; with a
display, MuJoCo's default (GLFW, a hidden window) is used.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from . import _validate as v
from .scene import build_scene
from .trial import TrialStates

__all__ = ["VideoInfo", "offscreen_renderer", "render_frames", "write_video"]


@dataclass(frozen=True)
class VideoInfo:
    """A written video: its path, frame count, frame rate (1/s) and size (pixels)."""

    path: Path
    frames: int
    fps: float
    width: int
    height: int


def _headless() -> bool:
    return sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                     or os.environ.get("WAYLAND_DISPLAY"))


def offscreen_renderer(model: mujoco.MjModel, *, height: int, width: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` that works on this machine (backend: the module docstring).
    Close it (``renderer.close()`` or ``with``) when done."""
    from mujoco.rendering.classic import gl_context

    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen in ("egl", "osmesa") or not _headless():
        return mujoco.Renderer(model, height=height, width=width)
    from mujoco.egl import GLContext as EGLContext

    saved = gl_context.GLContext
    gl_context.GLContext = EGLContext  # the Renderer reads it when it makes its context
    try:
        return mujoco.Renderer(model, height=height, width=width)
    finally:
        gl_context.GLContext = saved


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)  # Pillow's bundled scalable font
    except (TypeError, OSError):  # an old Pillow or one without FreeType: the bitmap font
        return ImageFont.load_default()


def _overlay(frame: np.ndarray, lines: list[str], font) -> np.ndarray:
    from PIL import Image, ImageDraw

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img, "RGBA")
    pad = max(4, frame.shape[0] // 80)
    boxes = [draw.textbbox((0, 0), t, font=font) for t in lines]
    w = max(b[2] for b in boxes) + 2 * pad
    line_h = max(b[3] for b in boxes) + pad // 2
    draw.rectangle([0, 0, w, line_h * len(lines) + 2 * pad], fill=(0, 0, 0, 160))
    for i, t in enumerate(lines):
        draw.text((pad, pad + i * line_h), t, font=font, fill=(255, 255, 255, 255))
    return np.asarray(img)


def render_frames(states: TrialStates, *, camera: str = "closeup", width: int = 640,
                  height: int = 480, overlay: bool = True, shadows: bool = False,
                  title: str | None = None) -> Iterator[np.ndarray]:
    """One RGB frame (height, width, 3) uint8 per recorded state.

    Args:
        states: a trial's recorded states (``TrialResult.states``).
        camera: a camera of the scene: ``"closeup"`` (the screw head) or ``"overview"``.
        width, height: pixels; at most the scene's off-screen buffer (1280 x 960).
        overlay: draw the phase name and time (and ``title``) into the frame.
        shadows: render shadows and reflections (about 4x slower with a software renderer).
        title: an extra first overlay line (e.g. ``"hold, seed 3"``).
    """
    if not isinstance(states, TrialStates):
        raise TypeError(f"states must be TrialStates (run the trial with record_states=N), "
                        f"got {type(states).__name__}")
    width = v.integer("width", width, low=16, high=1280)
    height = v.integer("height", height, low=16, high=960)
    scene = build_scene(states.scene)
    model, data = scene.model, scene.data
    names = [model.camera(i).name for i in range(model.ncam)]
    if camera not in names:
        raise ValueError(f"camera must be one of {names}, got {camera!r}")
    font = _font(max(10, height // 28))
    renderer = offscreen_renderer(model, height=height, width=width)
    try:
        for t, q, phase in zip(states.time, states.qpos, states.phase):
            data.qpos[:] = q
            data.time = t
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            if not shadows:
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            frame = renderer.render()
            if overlay:
                lines = ([title] if title else []) + [f"{phase}   t = {t:7.3f} s"]
                frame = _overlay(frame, lines, font)
            yield frame
    finally:
        renderer.close()


def write_video(states: TrialStates, path: str | Path, *, fps: float | None = None,
                speed: float = 1.0, camera: str = "closeup", width: int = 640,
                height: int = 480, title: str | None = None, progress: bool = False,
                **render_options) -> VideoInfo:
    """Render ``states`` into an MP4 at ``path``.

    Args:
        states: a trial's recorded states.
        path: the output file (``.mp4``).
        fps: frame rate; default: the recording's (1 / spacing of the states) times
            ``speed``, so ``speed=1`` plays in simulated real time.
        speed: playback speed when ``fps`` is not given.
        camera, width, height, title: as :func:`render_frames` (width and height are rounded
            down to multiples of 16 for H.264).
        progress: show a tqdm bar.

    Returns:
        :class:`VideoInfo`.
    """
    import imageio.v2 as imageio

    if not isinstance(states, TrialStates):
        raise TypeError(f"states must be TrialStates (run the trial with record_states=N), "
                        f"got {type(states).__name__}")
    if not isinstance(path, str | Path):
        raise TypeError(f"path must be a str or a Path, got {type(path).__name__}")
    if len(states) == 0:
        raise ValueError("states must hold at least one state, got none")
    speed = v.positive("speed", speed)
    if fps is None:
        dt = np.diff(states.time)
        dt = dt[dt > 0]
        fps = speed / float(np.median(dt)) if len(dt) else 30.0
    fps = v.real("fps", fps, low=1.0, high=1000.0)
    width, height = (width // 16) * 16, (height // 16) * 16
    path = Path(path)
    frames = render_frames(states, camera=camera, width=width, height=height, title=title,
                           **render_options)
    if progress:
        from tqdm.auto import tqdm

        frames = tqdm(frames, total=len(states), unit="frame", desc="video")
    n = 0
    with imageio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                            pixelformat="yuv420p", macro_block_size=16,
                            ffmpeg_log_level="error") as writer:
        for frame in frames:
            writer.append_data(frame)
            n += 1
    return VideoInfo(path=path, frames=n, fps=fps, width=width, height=height)
