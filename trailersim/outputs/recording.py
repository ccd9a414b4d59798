"""A run as a rerun recording (``DIR/run.rrd``): scrub both engines' trains in time, beside their curves.

What the recording holds, on one timeline ``sim_time`` (the simulation clock):

- ``/world/path``: the reference path (static, a green line on the floor);
- ``/world/obstacles``: the walls, boxes and cylinders, ``/world/elevation`` the ramps and sills (static);
- ``/ENGINE/bodies``: the robot's and each trailer's footprint as a box at every control step. With
  both engines the physics train is solid and the kinematic one a translucent ghost, as in the video;
- ``/ENGINE/hinge``: the tracked hinge point at every step, and ``/ENGINE/hinge_trace`` its whole path
  (static); ``/ENGINE/reference``: the reference point at every step;
- ``/ENGINE/COLUMN``: every column of ``ENGINE.csv`` but ``t`` as a scalar time series, the same
  doubles as the CSV.

The default layout is a 3-D view of the floor beside two plots (the hinge error and the hitch
angles). rerun is an optional dependency (``pip install "trailersim[view]"``); ``rerun DIR/run.rrd``
opens the file. The bodies are drawn flat at their axles' height: the traces carry no pitch or roll.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from trailersim.engines import Engine
from trailersim.engines.trace import Trace
from trailersim.outputs.files import write_whole
from trailersim.scenario import Scenario

TIMELINE = "sim_time"
APPLICATION_ID = "trailersim"
BODY_HEIGHT_M = 0.12  # [m] the boxes' height (the footprints are flat)
PATH_SAMPLES = 400
ENGINE_RGBA = {  # solid physics, a ghost of the kinematic train over it (a lone engine is solid)
    Engine.PHYSICS: (230, 120, 30, 255),
    Engine.KINEMATIC: (60, 110, 220, 110),
}
PATH_RGBA = (25, 165, 50, 255)
HINGE_RGBA = (215, 25, 150, 255)
OBSTACLE_RGBA = (140, 140, 140, 255)
ELEVATION_RGBA = (190, 170, 120, 255)
INSTALL_HINT = 'rerun recordings need the rerun-sdk package: pip install "trailersim[view]"'


class RerunMissing(ImportError):
    """rerun-sdk is not installed (the message says how to install it)."""


def require_rerun() -> Any:
    """The ``rerun`` module.

    Raises:
        RerunMissing: it is not installed.
    """
    try:
        import rerun
    except ImportError:
        raise RerunMissing(INSTALL_HINT) from None
    return rerun


def body_poses(sc: Scenario, trace: Trace) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every body's footprint box at every row: centres ``(rows, n + 1, 3)``, half sizes ``(n + 1, 3)``
    and headings ``(rows, n + 1)`` [rad]."""
    from trailersim.world.geometry import rects_into
    from trailersim.world.records import footprint_array

    n = sc.vehicle.trailers
    cols = trace.configurations()
    thetas = cols[:, 2:]
    footprints = footprint_array(sc.footprints)
    rect = np.empty((n + 1, 5))
    centres = np.empty((len(cols), n + 1, 3))
    for r in range(len(cols)):
        rects_into(
            sc.vehicle.rear, sc.vehicle.front, footprints, cols[r, 0], cols[r, 1], thetas[r].copy(), rect
        )
        centres[r, :, :2] = rect[:, :2]
    centres[:, :, 2] = 0.5 * BODY_HEIGHT_M
    half = np.column_stack(
        [
            0.5 * (footprints[:, 1] + footprints[:, 2]),
            0.5 * footprints[:, 0],
            np.full(n + 1, 0.5 * BODY_HEIGHT_M),
        ]
    )
    return centres, half, thetas


def _yaw_quaternions(yaw: np.ndarray) -> np.ndarray:
    """Quaternions ``(x, y, z, w)`` of rotations by ``yaw`` about z, shape ``(..., 4)``."""
    q = np.zeros((*yaw.shape, 4))
    q[..., 2] = np.sin(0.5 * yaw)
    q[..., 3] = np.cos(0.5 * yaw)
    return q


def _log_world(rr: Any, rec: Any, sc: Scenario) -> None:
    s = np.linspace(0.0, sc.path.length, PATH_SAMPLES + 1)
    xy = sc.path.sample(s)[:, :2]
    strip = np.column_stack([xy, np.full(len(xy), 0.002)])
    rec.log("world/path", rr.LineStrips3D([strip], colors=[PATH_RGBA], radii=[0.008]), static=True)
    obstacles = sc.world.obstacles
    solids = [e.solid() for _, e in obstacles]
    _log_solids(rr, rec, "world/obstacles", solids, OBSTACLE_RGBA, labels=[name for name, _ in obstacles])
    _log_solids(rr, rec, "world/elevation", [e.solid() for e in sc.world.ground], ELEVATION_RGBA)


def _log_solids(
    rr: Any, rec: Any, entity: str, solids: list, rgba: tuple, labels: list[str] | None = None
) -> None:
    """The elements' solids (:class:`~trailersim.world.elements.Solid`) under ``entity``, static: the boxes
    as ``Boxes3D`` there, the cylinders as ``Cylinders3D`` under ``entity/cylinders``, each with its label
    when ``labels`` (one per solid) are given."""
    for kind, path in (("box", entity), ("cylinder", f"{entity}/cylinders")):
        picked = [i for i, s in enumerate(solids) if s.kind == kind]
        if not picked:
            continue
        chosen = [solids[i] for i in picked]
        named = {"labels": [labels[i] for i in picked]} if labels is not None else {}
        common = {"centers": [s.center for s in chosen], "colors": [rgba], "fill_mode": "solid", **named}
        if kind == "box":
            archetype = rr.Boxes3D(
                half_sizes=[s.half_size for s in chosen],
                quaternions=_yaw_quaternions(np.array([s.yaw_rad for s in chosen])),
                **common,
            )
        else:
            archetype = rr.Cylinders3D(
                lengths=[2 * s.half_size[2] for s in chosen], radii=[s.half_size[0] for s in chosen], **common
            )
        rec.log(path, archetype, static=True)


def _log_engine(rr: Any, rec: Any, sc: Scenario, engine: Engine, trace: Trace, ghost: bool) -> None:
    rows = len(trace.data)
    if not rows:
        return
    t = trace.column("t")
    times = [rr.TimeColumn(TIMELINE, duration=t)]
    centres, half, yaw = body_poses(sc, trace)
    bodies = len(half)
    rgba = ENGINE_RGBA[engine] if ghost else (*ENGINE_RGBA[engine][:3], 255)
    # sizes and colours once (static); the poses per step
    rec.log(
        f"{engine}/bodies",
        rr.Boxes3D(
            half_sizes=half, colors=[rgba], labels=["robot", *(f"trailer {i}" for i in range(1, bodies))]
        ),
        static=True,
    )
    rec.send_columns(
        f"{engine}/bodies",
        indexes=times,
        columns=rr.Boxes3D.columns(
            centers=centres.reshape(-1, 3), quaternions=_yaw_quaternions(yaw).reshape(-1, 4)
        ).partition(np.full(rows, bodies)),
    )
    hinge = np.column_stack([trace.column("hinge_x"), trace.column("hinge_y"), np.full(rows, BODY_HEIGHT_M)])
    rec.send_columns(
        f"{engine}/hinge",
        indexes=times,
        columns=rr.Points3D.columns(positions=hinge).partition(np.ones(rows, dtype=int)),
    )
    rec.log(
        f"{engine}/hinge_trace",
        rr.LineStrips3D([hinge], colors=[HINGE_RGBA if not ghost else (*HINGE_RGBA[:3], 120)], radii=[0.004]),
        static=True,
    )
    reference = np.column_stack([trace.column("ref_x"), trace.column("ref_y"), np.full(rows, 0.01)])
    rec.send_columns(
        f"{engine}/reference",
        indexes=times,
        columns=rr.Points3D.columns(positions=reference, colors=np.tile(PATH_RGBA, (rows, 1))).partition(
            np.ones(rows, dtype=int)
        ),
    )
    for i, name in enumerate(trace.columns):
        if name == "t":
            continue
        rec.send_columns(
            f"{engine}/{name}", indexes=times, columns=rr.Scalars.columns(scalars=trace.data[:, i])
        )


def _blueprint(rr: Any, sc: Scenario, engines: list[Engine]) -> Any:
    rrb = rr.blueprint
    spatial = ["/world/**"] + [
        f"/{e}/{part}" for e in engines for part in ("bodies", "hinge", "hinge_trace", "reference")
    ]
    hitch = [f"/{e}/phi_{i}" for e in engines for i in range(1, sc.vehicle.trailers + 1)]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="floor", origin="/", contents=spatial),
            rrb.Vertical(
                rrb.TimeSeriesView(name="hinge error err_m [m]", contents=[f"/{e}/err_m" for e in engines]),
                rrb.TimeSeriesView(name="hitch angles phi_i [rad]", contents=hitch),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="expanded"),
    )


def write_recording(path: str | Path, sc: Scenario, traces: Mapping[Engine, Trace]) -> None:
    """Write the run's traces as a rerun recording at ``path`` (renamed into place when complete).

    Raises:
        RerunMissing: rerun-sdk is not installed.
        OutputError: the file cannot be written.
    """
    rr = require_rerun()
    engines = [Engine(e) for e in traces]
    ghost = len(engines) > 1

    def write(tmp: str) -> None:
        rec = rr.RecordingStream(APPLICATION_ID, recording_id=f"{sc.name}-seed{sc.seed}")
        rec.save(tmp, default_blueprint=_blueprint(rr, sc, engines))
        rec.send_recording_name(f"{sc.name} (seed {sc.seed})")
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        _log_world(rr, rec, sc)
        for engine in engines:
            _log_engine(rr, rec, sc, engine, traces[engine], ghost and engine is Engine.KINEMATIC)
        rec.flush()
        rec.disconnect()

    write_whole(Path(path), write)


def read_scalars(path: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The scalar series of a recording: ``{"/ENGINE/COLUMN": (t [s], values)}`` (rerun's own reader)."""
    require_rerun()
    from rerun.chunk import RrdReader

    out: dict[str, tuple[list, list]] = {}
    for chunk in RrdReader(str(path)).stream():  # the recording, not the blueprint
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if "Scalars:scalars" not in names or TIMELINE not in names:
            continue
        t = batch.column(TIMELINE).cast("int64").to_numpy() * 1e-9
        values = np.array([v[0] for v in batch.column("Scalars:scalars").to_pylist()], dtype=float)
        ts, vs = out.setdefault(str(chunk.entity_path), ([], []))
        ts.append(t)
        vs.append(values)
    result = {}
    for name, (ts, vs) in out.items():
        t, v = np.concatenate(ts), np.concatenate(vs)
        order = np.argsort(t, kind="stable")
        result[name] = (t[order], v[order])
    return result
