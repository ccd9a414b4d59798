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
PATH_SAMPLES = 400  # points sampled on the reference path before it is simplified
TRACE_STEP_S = 0.5  # [s] between points of the drawn hinge trace before it is simplified
LINE_TOLERANCE_M = 0.003  # a drawn line leaves out the points it passes within this distance of

H264_ARGS = "-preset veryfast"  # x264 at 95 frames/s here against 42 at its default, and half the file
mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())


@dataclass(frozen=True, kw_only=True)
class RenderQuality:
    """What the off-screen renderer does per frame (measured: ``benchmarks/render_speed.py``).

    Off-screen rendering here is Mesa's llvmpipe, on the CPU: every pixel shaded and every triangle
    drawn costs. At 640 × 480 on two cores, the floor takes about 15 ms a frame and the sky 9 ms (hidden
    behind the floor from both cameras, which look down on it, so the ``fast`` quality skips it); 2×
    multisampling doubles the whole frame's cost and, at this size, thins the 3 px path and trace lines
    into broken dashes, so the ``fast`` quality has none; the casters' spheres and the wheels' cylinders
    at the model's 28 slices cost about as much as the floor (and twice that again for the translucent
    kinematic ghost, drawn back then front), and at 12 slices look the same at video size.

    Attributes:
        samples: multisampling of the off-screen buffer (0: none; the model's own is 4).
        shadows: the light casts shadows (a 2048² shadow map, rendered every frame).
        reflection: the floor reflects the train (the scene drawn a second time, mirrored).
        slices: the slices of the spheres, cylinders and capsules drawn (None: the model's own, 28),
            and half as many stacks.
        sky: the sky box is drawn (without it, what the floor does not cover is black).
    """

    samples: int
    shadows: bool
    reflection: bool
    slices: int | None = None
    sky: bool = True


QUALITIES = {
    "fast": RenderQuality(samples=0, shadows=False, reflection=False, slices=12, sky=False),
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
        quality: ``"fast"`` (no shadows, no floor reflection, no multisampling, coarser spheres and
            cylinders: the default) or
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


def simplify(points: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Indices of the points of a polyline (shape ``(m, 2)``) that keep it within ``tolerance_m``.

    Ramer–Douglas–Peucker: a point is left out when the segment between the points kept on either side
    passes within ``tolerance_m`` of it. The first and last points are always kept.
    """
    m = len(points)
    if m <= 2:
        return np.arange(m)
    keep = np.zeros(m, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, m - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        p, d = points[a], points[b] - points[a]
        inner = points[a + 1 : b] - p
        length = math.hypot(d[0], d[1])
        if length > 0.0:
            dist = np.abs(inner[:, 0] * d[1] - inner[:, 1] * d[0]) / length
        else:
            dist = np.hypot(inner[:, 0], inner[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tolerance_m:
            keep[a + 1 + k] = True
            stack += [(a, a + 1 + k), (a + 1 + k, b)]
    return np.flatnonzero(keep)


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
    """Trace rows shown by each frame: one every ``speedup / fps`` simulated seconds, and the run's last row
    (its end, where the overlay says how it ended) when that falls between two frames."""
    t_end = trace.data[-1, 0]
    frames = math.floor(t_end * options.fps / options.speedup + 1e-9) + 1
    last = len(trace.data) - 1
    rows = [min(round(i * options.speedup / options.fps * rate_hz), last) for i in range(frames)]
    if rows[-1] != last:
        rows.append(last)
    return rows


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
        if quality.slices is not None:  # read when the renderer makes its primitives' meshes
            self.model.vis.quality.numslices = quality.slices
            self.model.vis.quality.numstacks = max(2, quality.slices // 2)
        self.renderer = mujoco.Renderer(self.model, options.height, options.width, max_geom=4000)
        flags = self.renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = quality.shadows
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = quality.reflection
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = quality.sky
        path_xy = sc.path.sample(np.linspace(0.0, sc.path.length, PATH_SAMPLES + 1))[:, :2]
        self.path_xy = path_xy[simplify(path_xy, LINE_TOLERANCE_M)]
        if options.camera == "top":
            seen = self.path_xy if extent is None else np.vstack([self.path_xy, extent])
            fovy = float(self.model.vis.global_.fovy)
            self.camera: str | mujoco.MjvCamera = top_camera(seen, options.width / options.height, fovy)
        else:
            self.camera = "track"
        self.trace_every = max(1, round(TRACE_STEP_S * sc.controller.rate_hz))
        self._opt, self._pert = mujoco.MjvOption(), mujoco.MjvPerturb()
        self.lift_m = _highest_ground(sc)  # the lines are drawn above the world's ramps, sills and bumps
        self._trace: Trace | None = None

    def frame(self, main: Trace, row: int, ghost: Trace | None = None) -> np.ndarray:
        """Frame ``(height, width, 3)`` uint8 at ``main``'s row ``row``; ``ghost`` drawn translucent."""
        self.poser.pose(self.data, main, row)
        if self._trace is not main:  # the hinge's whole trace, simplified once: each frame draws a prefix
            self._trace = main
            hinge = main.data[:, [main.columns.index("hinge_x"), main.columns.index("hinge_y")]]
            points = hinge[:: self.trace_every]
            self._trace_xy, self._trace_rows = points, simplify(points, LINE_TOLERANCE_M) * self.trace_every
        shown = self._trace_xy[self._trace_rows[self._trace_rows <= row] // self.trace_every]
        here = main.data[row, [main.columns.index("hinge_x"), main.columns.index("hinge_y")]]
        return self._draw(np.vstack([shown, here]), ghost, row)

    def frame_at(self, x0: float, y0: float, theta0: float, phi, hinge_xy: np.ndarray) -> np.ndarray:
        """Frame of the train at ``(x0, y0, θ0)``, ``φ``, with the hinge's trace so far (``(m, 2)``, drawn
        as given)."""
        self.poser.pose_configuration(self.data, x0, y0, theta0, phi)
        return self._draw(hinge_xy, None, 0)

    def frame_of_loop(self, loop) -> np.ndarray:
        """Frame of a :class:`~trailersim.engines.loop.ClosedLoop`'s train now, with its hinge's trace so far
        (what the Gymnasium environments render)."""
        (x0, y0, th0), phi = loop.plant.pose(), loop.plant.hitch()
        hinge = loop.data[: loop.rows : self.trace_every, [loop.layout.hinge_x, loop.layout.hinge_y]]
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
        _add_line(scene, hinge, TRACE_RGBA, 0.005 + self.lift_m)
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()


class RunFrames:
    """The frames of one run, each by its trace row: the physics train solid, the kinematic a ghost, the
    overlay's band of text. With one engine, that engine's train is drawn solid."""

    def __init__(self, sc: Scenario, traces: Mapping[Engine, Trace], options: VideoOptions) -> None:
        self.engine = primary_engine(traces)
        self.main = main = traces[self.engine]
        self.ghost = traces.get(Engine.KINEMATIC) if self.engine is not Engine.KINEMATIC else None
        self.options = options
        hinge = main.data[:, [main.columns.index("hinge_x"), main.columns.index("hinge_y")]]
        self.renderer = FrameRenderer(sc, options, extent=hinge)
        self.rows = frame_rows(main, sc.controller.rate_hz, options)

    def frame(self, row: int) -> np.ndarray:
        main = self.main
        frame = self.renderer.frame(main, row, self.ghost)
        if self.options.overlay:
            last = row == len(main.data) - 1
            label = main.status.value if last else "ok"  # the status the run ends with, at its end
            if last and main.reason:
                label += f": {main.reason}"  # a collision names the body and the obstacle
            t, err = main.data[row, 0], main.data[row, main.columns.index("err_m")]
            text = f"t = {t:7.2f} s   {self.engine.value}   hinge error {1e3 * err:7.1f} mm   "
            frame = overlay_text(frame, text + label)
        return frame

    def close(self) -> None:
        self.renderer.close()


def render_frames(
    sc: Scenario, traces: Mapping[Engine, Trace], options: VideoOptions, rows: list[int] | None = None
) -> Iterator[np.ndarray]:
    """Frames ``(height, width, 3)`` uint8 of a run, in this process (see :class:`RunFrames`).

    Args:
        rows: the trace rows to show (default: :func:`frame_rows`).
    """
    frames = RunFrames(sc, traces, options)
    try:
        for row in frames.rows if rows is None else rows:
            yield frames.frame(row)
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
            tmp, shape=(options.height, options.width), fps=options.fps, codec="h264", ffmpeg_args=H264_ARGS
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
