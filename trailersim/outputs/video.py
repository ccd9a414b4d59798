"""Off-screen videos and stills of runs: the generated model posed from a trace, the path drawn in.

MuJoCo renders off-screen (``MUJOCO_GL``, set to ``egl`` by default when
trailersim is imported) and mediapy writes H.264 with the ffmpeg binary that
``imageio-ffmpeg`` ships, so no system ffmpeg is needed. This is the only module
that imports mediapy.

Both engines are rendered from their traces by posing the same model (free
joint from ``x0, y0, θ0``, hitch joints from ``φ_i``): a kinematic run needs no
physics at all. With both engines the physics train is drawn solid and the
kinematic one as a translucent ghost on top of it, so slip shows as the gap
between them. The reference path is a green line, the hinge's trace a magenta
one.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import imageio_ffmpeg
import mediapy
import mujoco
import numpy as np
from dm_control import mjcf

from trailersim.engines import Engine, primary_engine
from trailersim.engines.loop import Trace
from trailersim.mjcf.pose import Poser
from trailersim.mjcf.scene import OFFSCREEN_SIZE_PX, build_model
from trailersim.outputs.files import FILE_MODE
from trailersim.scenario import Scenario

PATH_RGBA = np.array([0.1, 0.65, 0.2, 1.0], dtype=np.float32)  # reference path
TRACE_RGBA = np.array([0.85, 0.1, 0.6, 1.0], dtype=np.float32)  # hinge trace
GHOST_ALPHA = 0.35  # opacity of the kinematic train over the physics one
LINE_WIDTH_PX = 3.0
PATH_SAMPLES = 400  # line segments of the drawn reference path
TRACE_STEP_S = 0.5  # [s] between points of the drawn hinge trace
FAST_SAMPLES = 2  # multisampling of the "fast" quality (chosen by measurement, see RenderQuality)

mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())


@dataclass(frozen=True, kw_only=True)
class RenderQuality:
    """What the off-screen renderer does per frame (measured: ``benchmarks/render_speed.py --quality``).

    Attributes:
        samples: multisampling of the off-screen buffer (0: none; the model's own is 4).
        shadows: the light casts shadows (a 2048² shadow map, rendered every frame).
        reflection: the floor reflects the train (the scene drawn a second time, mirrored).
    """

    samples: int
    shadows: bool
    reflection: bool


QUALITIES = {
    "fast": RenderQuality(samples=FAST_SAMPLES, shadows=False, reflection=False),
    "best": RenderQuality(samples=4, shadows=True, reflection=True),  # the model's own settings
}
DEFAULT_QUALITY = "fast"


@dataclass(frozen=True, kw_only=True)
class VideoOptions:
    """How a video looks.

    Attributes:
        width, height: frame size [px]; even, at most 1280 × 720 (the model's
            off-screen buffer).
        fps: frames per second of the video.
        speedup: simulated seconds per video second.
        camera: "track" (follows the train) or "top" (the whole path from above).
        overlay: draw a band of text on each frame: simulated time, engine, hinge error and, on the
            last frame, how the run ended.
        quality: ``"fast"`` (no shadows, no floor reflection, light multisampling: the default) or
            ``"best"`` (the model's own: shadows, reflection, 4× multisampling), see :data:`QUALITIES`.
    """

    width: int = 640
    height: int = 480
    fps: int = 30
    speedup: float = 20.0
    camera: str = "track"
    overlay: bool = True  # a band of text on each frame: time, engine, hinge error, status
    quality: str = DEFAULT_QUALITY

    def __post_init__(self) -> None:
        max_w, max_h = OFFSCREEN_SIZE_PX
        if not (2 <= self.width <= max_w and 2 <= self.height <= max_h):
            raise ValueError(f"video size must be within {max_w} x {max_h} (the model's off-screen buffer)")
        if self.width % 2 or self.height % 2:
            raise ValueError("H.264 needs an even video width and height")
        if self.camera not in ("track", "top"):
            raise ValueError('camera must be "track" or "top"')
        if self.quality not in QUALITIES:
            raise ValueError(f"quality must be one of {', '.join(QUALITIES)}")
        if not 1 <= self.fps <= MAX_FPS:
            raise ValueError(f"fps must be within 1 and {MAX_FPS}")
        if not (MIN_SPEEDUP <= self.speedup <= MAX_SPEEDUP):  # NaN fails too
            raise ValueError(
                f"speedup must be within {MIN_SPEEDUP:g} and {MAX_SPEEDUP:g} simulated s per video s"
            )

    def frames(self, duration_s: float) -> int:
        """Frames of a video of ``duration_s`` simulated seconds."""
        return math.ceil(duration_s * self.fps / self.speedup) + 1


MAX_FPS = 240
MIN_SPEEDUP, MAX_SPEEDUP = 0.01, 1e5  # simulated seconds per video second
MAX_FRAMES = 100_000  # frames of one video (about 10 minutes at 30 fps of 640 x 480 H.264)


class TracePoser:
    """Poses a MuJoCo model of the scenario's vehicle from trace rows.

    Args:
        sc: the scenario (its vehicle, payloads, casters and floor).
    """

    def __init__(self, sc: Scenario) -> None:
        vm = build_model(sc.physics)
        physics = mjcf.Physics.from_mjcf_model(vm.root)
        self.model = physics.model.ptr
        self._poser = Poser(physics, vm, sc.physics.hitch_height_m)

    def new_data(self) -> mujoco.MjData:
        return mujoco.MjData(self.model)

    def pose(self, data: mujoco.MjData, trace: Trace, row: int) -> None:
        """Set ``data`` to the configuration of ``trace`` row ``row`` (kinematics only)."""
        c = trace.columns
        r = trace.data[row]
        phi = [r[c.index(f"phi_{i}")] for i in range(1, len(self._poser.hitch_qpos) + 1)]
        self.pose_configuration(data, r[c.index("x0")], r[c.index("y0")], r[c.index("theta0")], phi)

    def pose_configuration(self, data: mujoco.MjData, x0: float, y0: float, theta0: float, phi) -> None:
        """Set ``data`` to the robot pose ``(x0, y0, θ0)`` and hitch angles ``φ`` (kinematics only)."""
        self._poser.set(data.qpos, x0, y0, theta0, phi)
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)  # the tracking camera follows the subtree's centre of mass
        mujoco.mj_camlight(self.model, data)


def top_camera(points: np.ndarray, aspect: float, fovy_deg: float, margin_m: float = 1.0) -> mujoco.MjvCamera:
    """A free camera looking straight down on ``points`` (shape ``(m, 2)``), +x right, +y up."""
    lo, hi = points.min(axis=0) - margin_m, points.max(axis=0) + margin_m
    half_y = max(0.5 * (hi[1] - lo[1]), 0.5 * (hi[0] - lo[0]) / aspect)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.0]
    cam.distance = half_y / math.tan(math.radians(fovy_deg) / 2)
    cam.azimuth = 90.0
    cam.elevation = -90.0
    return cam


def _add_line(scene: mujoco.MjvScene, points: np.ndarray, rgba: np.ndarray, z: float) -> None:
    """Append a polyline (points shape ``(m, 2)``) as line geoms, as many as the scene has room for."""
    room = scene.maxgeom - scene.ngeom
    for a, b in zip(points[:-1][:room], points[1:][:room], strict=True):
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
        mujoco.mjv_connector(
            g, mujoco.mjtGeom.mjGEOM_LINE, LINE_WIDTH_PX, np.array([a[0], a[1], z]), np.array([b[0], b[1], z])
        )
        scene.ngeom += 1


def _highest_ground(sc: Scenario) -> float:
    """The highest point of the world's ground [m] (0 on a flat floor)."""
    w = sc.world
    heights = [e.height_m for e in w.ground]
    if w.heightfield is not None:
        heights.append(float(w.heightfield.heights.max()))
    return max(heights, default=0.0)


def frame_rows(trace: Trace, rate_hz: float, options: VideoOptions) -> list[int]:
    """Trace rows shown by each frame: one every ``speedup / fps`` simulated seconds."""
    t_end = trace.data[-1, 0]
    frames = math.floor(t_end * options.fps / options.speedup + 1e-9) + 1
    return [
        min(round(i * options.speedup / options.fps * rate_hz), len(trace.data) - 1) for i in range(frames)
    ]


class FrameRenderer:
    """Draws frames of a scenario's run: the train posed from a trace row, the path and the hinge's trace.

    Args:
        sc: the scenario (its model, path and control rate).
        options: frame size and camera.
        extent: points ``(m, 2)`` the ``top`` camera must see besides the path (the hinge's trace).
    """

    def __init__(self, sc: Scenario, options: VideoOptions, extent: np.ndarray | None = None) -> None:
        self.poser = poser = TracePoser(sc)
        self.model = poser.model
        self.data, self.ghost_data = poser.new_data(), poser.new_data()
        quality = QUALITIES[options.quality]
        self.model.vis.quality.offsamples = quality.samples  # read when the renderer's buffer is made
        self.renderer = mujoco.Renderer(self.model, options.height, options.width, max_geom=4000)
        flags = self.renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = quality.shadows
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = quality.reflection
        self.path_xy = sc.path.sample(np.linspace(0.0, sc.path.length, PATH_SAMPLES + 1))[:, :2]
        if options.camera == "top":
            seen = self.path_xy if extent is None else np.vstack([self.path_xy, extent])
            fovy = float(self.model.vis.global_.fovy)
            self.camera: str | mujoco.MjvCamera = top_camera(seen, options.width / options.height, fovy)
        else:
            self.camera = "track"
        self.trace_every = max(1, round(TRACE_STEP_S * sc.controller.rate_hz))
        self._opt, self._pert = mujoco.MjvOption(), mujoco.MjvPerturb()
        self.lift_m = _highest_ground(sc)  # the lines are drawn above the world's ramps, sills and bumps

    def frame(self, main: Trace, row: int, ghost: Trace | None = None) -> np.ndarray:
        """Frame ``(height, width, 3)`` uint8 at ``main``'s row ``row``; ``ghost`` drawn translucent."""
        self.poser.pose(self.data, main, row)
        hinge = main.data[: row + 1, [main.columns.index("hinge_x"), main.columns.index("hinge_y")]]
        return self._draw(hinge, ghost, row)

    def frame_at(self, x0: float, y0: float, theta0: float, phi, hinge_xy: np.ndarray) -> np.ndarray:
        """Frame of the train at ``(x0, y0, θ0)``, ``φ``, with the hinge's trace so far (``(m, 2)``)."""
        self.poser.pose_configuration(self.data, x0, y0, theta0, phi)
        return self._draw(hinge_xy, None, 0)

    def frame_of_loop(self, loop) -> np.ndarray:
        """Frame of a :class:`~trailersim.engines.loop.ClosedLoop`'s train now, with its hinge's trace so far
        (what the Gymnasium environments render)."""
        (x0, y0, th0), phi = loop.plant.pose(), loop.plant.hitch()
        hinge = loop.data[: loop.rows, [loop.layout.hinge_x, loop.layout.hinge_y]]
        return self.frame_at(x0, y0, th0, phi, np.vstack([hinge, loop.tracked_point(x0, y0, th0, phi)]))

    def _draw(self, hinge: np.ndarray, ghost: Trace | None, row: int) -> np.ndarray:
        poser, model = self.poser, self.model
        self.renderer.update_scene(self.data, camera=self.camera)
        scene = self.renderer.scene
        if ghost is not None:
            first = scene.ngeom
            poser.pose(self.ghost_data, ghost, min(row, len(ghost.data) - 1))
            mujoco.mjv_addGeoms(
                model, self.ghost_data, self._opt, self._pert, mujoco.mjtCatBit.mjCAT_DYNAMIC, scene
            )
            for g in range(first, scene.ngeom):
                scene.geoms[g].rgba[3] *= GHOST_ALPHA
        _add_line(scene, self.path_xy, PATH_RGBA, 0.003 + self.lift_m)
        _add_line(scene, np.vstack([hinge[:: self.trace_every], hinge[-1]]), TRACE_RGBA, 0.005 + self.lift_m)
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()


def render_frames(
    sc: Scenario, traces: Mapping[Engine, Trace], options: VideoOptions, rows: list[int] | None = None
) -> Iterator[np.ndarray]:
    """Frames ``(height, width, 3)`` uint8 of a run: the physics train solid, the kinematic a ghost.

    With one engine, that engine's train is drawn solid.

    Args:
        rows: the trace rows to show (default: :func:`frame_rows`).
    """
    main_engine = primary_engine(traces)
    main = traces[main_engine]
    ghost = traces.get(Engine.KINEMATIC) if main_engine is not Engine.KINEMATIC else None
    hinge = main.data[:, [main.columns.index("hinge_x"), main.columns.index("hinge_y")]]
    frames = FrameRenderer(sc, options, extent=hinge)
    t, err = main.column("t"), main.column("err_m")
    try:
        for row in frame_rows(main, sc.controller.rate_hz, options) if rows is None else rows:
            frame = frames.frame(main, row, ghost)
            if options.overlay:
                last = row == len(main.data) - 1
                label = main.status.value if last else "ok"  # the status the run ends with, at its end
                if last and main.reason:
                    label += f": {main.reason}"  # a collision names the body and the obstacle
                text = f"t = {t[row]:7.2f} s   {main_engine.value}   hinge error {1e3 * err[row]:7.1f} mm   "
                frame = overlay_text(frame, text + label)
            yield frame
    finally:
        frames.close()


def overlay_text(frame: np.ndarray, text: str) -> np.ndarray:
    """``frame`` with ``text`` on a dark band along its top (simulated time, engine, hinge error, status)."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    size = max(10, frame.shape[0] // 32)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: the fixed bitmap font
        font = ImageFont.load_default()
    band = size + 8
    draw.rectangle([0, 0, frame.shape[1], band], fill=(20, 20, 20))
    draw.text((6, 4), text, fill=(240, 240, 240), font=font)
    return np.asarray(image)


def write_video(
    path: str | Path,
    sc: Scenario,
    traces: Mapping[Engine, Trace],
    options: VideoOptions,
    progress: Callable[[int], None] | None = None,
) -> int:
    """Render a run to an H.264 MP4 at ``path``; returns the number of frames written.

    Args:
        progress: called after every frame with the count so far.
    """
    path = Path(path)
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".part" + path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    count = 0
    try:
        with mediapy.VideoWriter(
            tmp, shape=(options.height, options.width), fps=options.fps, codec="h264"
        ) as writer:
            for frame in render_frames(sc, traces, options):
                writer.add_image(frame)
                count += 1
                if progress is not None:
                    progress(count)
        os.chmod(tmp, FILE_MODE)
        tmp.replace(path)
    finally:  # a failed or interrupted render leaves no part file behind
        tmp.unlink(missing_ok=True)
    return count


def write_still(
    path: str | Path, sc: Scenario, traces: Mapping[Engine, Trace], options: VideoOptions, t_s: float
) -> None:
    """One frame at simulated time ``t_s`` as a PNG (for documentation)."""
    main = traces[primary_engine(traces)]
    row = min(round(t_s * sc.controller.rate_hz), len(main.data) - 1)
    mediapy.write_image(path, next(render_frames(sc, traces, options, rows=[row])))
