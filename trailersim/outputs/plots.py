"""Figures: a run's paper-style plots (Figs. 5-10) and a batch's metric against a swept key.

A run's figures (:func:`write_plots`: inputs, hitch angles, XY traces,
tracking error) overlay the engines that ran (kinematic solid, physics
dashed), with units on every axis. Matplotlib's non-interactive Agg back end
is used, so plotting needs no display.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from trailersim.engines import Engine
from trailersim.engines.loop import Trace
from trailersim.kinematics.chain import axle_positions
from trailersim.outputs.tables import VERDICT
from trailersim.scenario import Scenario
from trailersim.world.elements import rectangle_outline

STYLE = {Engine.KINEMATIC: {"linestyle": "-"}, Engine.PHYSICS: {"linestyle": "--"}}
DPI = 120
XY_STRIDE_S = 0.2  # [s] between the plotted points of the axle traces


GROUND_STYLE = {"ramps": {"fill": False, "hatch": "//", "color": "0.5"}}  # by list; else a grey fill


def _draw_world(ax, sc: Scenario, traces: Mapping[str, Trace]) -> None:
    """The obstacles (filled), the ramps, sills and height field (outlined), and the footprints' swept
    band of the primary engine (the footprints every second, shaded)."""
    from matplotlib.patches import Polygon

    world = sc.world
    for _, element in world.obstacles:
        ax.add_patch(Polygon(element.outline(), closed=True, color="0.35", alpha=0.9))
    for element in world.ground:
        style = GROUND_STYLE.get(element.KEY, {"color": "0.5", "alpha": 0.8})
        ax.add_patch(Polygon(element.outline(), closed=True, **style))
    if world.heightfield is not None:
        (cx, cy), (sx, sy) = world.heightfield.center, world.heightfield.size
        ax.add_patch(
            Polygon(rectangle_outline(cx, cy, sx / 2, sy / 2, 0.0), fill=False, linestyle=":", color="0.4")
        )
    if world.empty or not traces:
        return
    from trailersim.engines import primary_engine
    from trailersim.world.geometry import rects_into
    from trailersim.world.records import footprint_array

    tr = traces[primary_engine(traces)]
    n = sc.vehicle.trailers
    fps = footprint_array(sc.footprints)
    rects = np.empty((n + 1, 5))
    stride = max(1, round(1.0 * sc.controller.rate_hz))
    for q in tr.configurations()[::stride]:
        rects_into(sc.vehicle.rear, sc.vehicle.front, fps, q[0], q[1], q[2:].copy(), rects)
        for rect in rects:
            ax.add_patch(
                Polygon(rectangle_outline(*rect), closed=True, color="tab:orange", alpha=0.06, linewidth=0)
            )


def _axle_tracks(sc: Scenario, trace: Trace, stride: int) -> np.ndarray:
    """Axle midpoints of bodies 0..n every ``stride`` rows, shape ``(m, n + 1, 2)``."""
    states = trace.configurations()[::stride]
    return np.array([axle_positions(sc.vehicle, q[0], q[1], q[2:].tolist()) for q in states]).reshape(
        len(states), sc.vehicle.trailers + 1, 2
    )


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def write_plots(out_dir: str | Path, sc: Scenario, traces: Mapping[Engine, Trace]) -> list[Path]:
    """Write ``inputs.png``, ``hitch.png``, ``xy.png`` and ``error.png`` into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []

    fig, (ax_v, ax_w) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for engine, tr in traces.items():
        t = tr.column("t")
        ax_v.plot(t, tr.column("v0_cmd"), label=engine, **STYLE.get(engine, {}))
        ax_w.plot(t, tr.column("w0_cmd"), label=engine, **STYLE.get(engine, {}))
    for ax, lim in ((ax_v, sc.limits.v_max_mps), (ax_w, sc.limits.w_max_radps)):
        ax.axhline(lim, color="0.6", linewidth=0.8)
        ax.axhline(-lim, color="0.6", linewidth=0.8)
        ax.grid(alpha=0.3)
    ax_v.set_ylabel("$v_0$ [m/s]")
    ax_w.set_ylabel(r"$\omega_0$ [rad/s]")
    ax_w.set_xlabel("time [s]")
    ax_v.set_title(f"{sc.name}: robot inputs (grey: limits)")
    ax_v.legend(loc="best")
    written.append(_save(fig, out / "inputs.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for engine, tr in traces.items():
        t = tr.column("t")
        for i, col in enumerate(tr.columns_like("phi_").T, start=1):
            ax.plot(
                t,
                col,
                color=colours[(i - 1) % len(colours)],
                label=f"$\\varphi_{i}$ {engine}",
                **STYLE.get(engine, {}),
            )
    ax.axhline(sc.limits.hitch_max_rad, color="0.6", linewidth=0.8)
    ax.axhline(-sc.limits.hitch_max_rad, color="0.6", linewidth=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"hitch angle $\varphi_i$ [rad]")
    ax.set_title(f"{sc.name}: relative angles (grey: jackknife limit)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small", ncol=2)
    written.append(_save(fig, out / "hitch.png"))

    fig, ax = plt.subplots(figsize=(7, 7))
    path_xy = sc.path.sample(np.linspace(0.0, sc.path.length, 600))[:, :2]
    ax.plot(path_xy[:, 0], path_xy[:, 1], color="black", linewidth=1.5, label="reference path")
    for engine, tr in traces.items():
        stride = max(1, round(XY_STRIDE_S * sc.controller.rate_hz))
        axles = _axle_tracks(sc, tr, stride)
        style = STYLE.get(engine, {})
        for i in range(axles.shape[1]):
            ax.plot(
                axles[:, i, 0],
                axles[:, i, 1],
                linewidth=0.7,
                alpha=0.6,
                color=colours[(i + 1) % len(colours)],
                **style,
            )
        ax.plot(
            tr.column("hinge_x"), tr.column("hinge_y"), color=colours[0], label=f"hinge {engine}", **style
        )
    _draw_world(ax, sc, traces)
    hinges = [np.column_stack([tr.column("hinge_x"), tr.column("hinge_y")]) for tr in traces.values()]
    span = np.ptp(np.vstack([path_xy, *hinges]), axis=0)
    if max(span) < 5 * max(min(span), 1e-9):  # equal scales unless the picture is a thin strip
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{sc.name}: hinge (and axle) traces")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    written.append(_save(fig, out / "xy.png"))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for engine, tr in traces.items():
        ax.plot(tr.column("t"), 1e3 * tr.column("err_m"), label=engine, **STYLE.get(engine, {}))
    ax.axvline(sc.metrics.settle_after_s, color="0.6", linewidth=0.8)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$|p_d - h|$ [mm]")
    ax.set_title(f"{sc.name}: tracking error of the hinge (grey: settled from here)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    written.append(_save(fig, out / "error.png"))
    return written


def _axis_label(value: Any) -> Any:
    """A swept value as a point on an axis: a number as it is, anything else (a list, a table, a string,
    a mix) as its JSON text."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return value
    return json.dumps(value, sort_keys=True, default=str)


def plot_metric(out: Path, rows: Sequence[Mapping[str, Any]], metric: str, key: str) -> Path:
    """Mean (and min–max over the other swept values and seeds) of ``metric`` against swept ``key``."""
    col = f"swept.{key}"
    fig, ax = plt.subplots(figsize=(7, 4))
    for engine in sorted({r["engine"] for r in rows}):
        pts: dict[Any, list[float]] = {}
        for r in rows:
            v = r.get(metric)
            if r["engine"] == engine and col in r and isinstance(v, int | float) and math.isfinite(v):
                pts.setdefault(_axis_label(r[col]), []).append(float(v))
        if not pts:
            continue
        numeric = all(isinstance(x, int | float) for x in pts)
        xs = sorted(pts) if numeric else list(pts)  # lists, tables or mixed types: in the order of the grid
        mean = [np.mean(pts[x]) for x in xs]
        lo = [np.min(pts[x]) for x in xs]
        hi = [np.max(pts[x]) for x in xs]
        positions = xs if numeric else list(range(len(xs)))
        ax.plot(positions, mean, marker="o", label=engine)
        ax.fill_between(positions, lo, hi, alpha=0.2)
        if positions is not xs:
            ax.set_xticks(positions, [str(x) for x in xs])
    ax.set_xlabel(key)
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} against {key} (line: mean; band: min-max)")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    else:  # no run gave a finite value (every run failed, or none reached the settled window)
        ax.text(0.5, 0.5, f"no finite {metric}", ha="center", va="center", transform=ax.transAxes)
    fig.tight_layout()
    path = out / f"plot_{metric.replace('.', '_')}_vs_{key.replace('.', '_')}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


FAILURE_MARK = {
    "stalled": "S",
    "collision": "C",
    "jackknife": "J",
    "lost_track": "L",
    "diverged": "D",
    "error": "E",
    "unsupported": "–",
}
MARKS_LEGEND = "J jackknife, L lost track, D diverged, S stalled, C collision"  # the failures' letters
NOT_HELD = "*"  # after a cell's mark: a physics verdict in it did not hold at a finer step (--verify)
NOT_HELD_LEGEND = ", * a physics verdict that did not hold at a finer step"


def _not_held(runs: Sequence[Mapping[str, Any]]) -> bool:
    """Whether any of ``runs`` (table rows) is a physics verdict that did not hold at a finer step."""
    return any(r.get(VERDICT) is False for r in runs)


def _heatmap(
    ax,
    values: np.ndarray,
    marks: list[list[str]],
    *,
    cmap: str,
    norm,
    xticks,
    yticks,
    label: str,
    origin="lower",
):
    """A grid of cells coloured by ``values`` (NaN: grey) with a text mark in each (white on dark cells)."""
    colours = plt.get_cmap(cmap).with_extremes(bad="0.85")
    image = ax.imshow(np.ma.masked_invalid(values), cmap=colours, norm=norm, aspect="auto", origin=origin)
    for i, row in enumerate(marks):
        for j, mark in enumerate(row):
            if mark:
                v = values[i, j]
                dark = math.isfinite(v) and norm is not None and sum(colours(norm(v))[:3]) < 1.5
                ax.text(j, i, mark, ha="center", va="center", fontsize=8, color="white" if dark else "black")
    ax.set_xticks(range(len(xticks)), xticks, rotation=30, ha="right")
    ax.set_yticks(range(len(yticks)), yticks)
    ax.figure.colorbar(image, ax=ax, label=label, shrink=0.9)


def _rms_norm(values: np.ndarray):
    finite = values[np.isfinite(values) & (values > 0)]
    if not finite.size:
        return None
    hi = float(finite.max())
    lo = max(float(finite.min()), hi * 1e-4)  # four decades: an exact run's 1e-14 would flatten the rest
    return matplotlib.colors.LogNorm(vmin=lo, vmax=max(hi, lo * 1.01), clip=True)


def plot_league(out: Path, table: Sequence[Mapping[str, Any]], controllers: Sequence[str]) -> Path:
    """``league.png``: settled RMS by scenario (rows) and controller (columns), a panel per engine;
    a failed cell is grey with its status's letter (:data:`FAILURE_MARK`: J jackknife, L lost track,
    D diverged, S stalled, C collision, E error, – not covered)."""
    engines = sorted({r["engine"] for r in table})
    scenarios = sorted({r["scenario"] for r in table})
    fig, axes = plt.subplots(
        1,
        len(engines),
        figsize=(2.2 + 1.3 * len(controllers) * len(engines), 2.4 + 0.42 * len(scenarios)),
        squeeze=False,
    )
    shown_not_held = False
    for ax, engine in zip(axes[0], engines, strict=True):
        values = np.full((len(scenarios), len(controllers)), np.nan)
        marks = [[""] * len(controllers) for _ in scenarios]
        for r in table:
            if r["engine"] != engine or r["controller"] not in controllers:
                continue
            i, j = scenarios.index(r["scenario"]), list(controllers).index(r["controller"])
            if r["status"] == "ok" and r["settled_rms_m"] is not None:
                values[i, j] = 1e3 * r["settled_rms_m"]
                marks[i][j] = f"{values[i, j]:.3g}"
            else:
                marks[i][j] = FAILURE_MARK.get(r["status"], "?")
            if r.get("verdicts_held", 0) < r.get("verified", 0):
                marks[i][j] += NOT_HELD
                shown_not_held = True
        _heatmap(
            ax,
            values,
            marks,
            cmap="viridis",
            norm=_rms_norm(values),
            xticks=list(controllers),
            yticks=scenarios,
            label="settled RMS [mm]",
            origin="upper",
        )
        ax.set_title(engine)
    legend = MARKS_LEGEND + ", – not covered" + (NOT_HELD_LEGEND if shown_not_held else "")
    fig.suptitle("settled tracking error by controller\n" + legend)
    return _save(fig, out / "league.png")


def _axis_values(rows: Sequence[Mapping[str, Any]], key: str) -> list:
    values = {json.dumps(r[f"swept.{key}"]) for r in rows if f"swept.{key}" in r}
    decoded = [json.loads(v) for v in values]
    numeric = all(isinstance(v, int | float) for v in decoded)
    return sorted(decoded) if numeric else sorted(decoded, key=json.dumps)


def plot_survival_maps(
    out: Path,
    rows: Sequence[Mapping[str, Any]],
    x_key: str,
    y_key: str,
    metric: str = "tracking.settled_rms_m",
) -> list[Path]:
    """Survival maps of a sweep over two keys: ``map_CONTROLLER.png`` (``map.png`` when the controller is
    not swept), a row per engine with two panels: the share of seeds that ended ``ok`` (the letter of the
    most frequent failure in the cell, and :data:`NOT_HELD` when a verdict in it did not hold at a finer
    step), and the median ``metric`` over those that did."""
    by_controller: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        by_controller.setdefault(str(r.get("swept.controller.kind", "")), []).append(r)
    xs, ys = _axis_values(rows, x_key), _axis_values(rows, y_key)
    paths = []
    for kind, group in sorted(by_controller.items()):
        shown_not_held = False
        engines = sorted({r["engine"] for r in group})
        fig, axes = plt.subplots(
            len(engines),
            2,
            figsize=(4.0 + 1.1 * len(xs) * 2, 0.8 + (1.0 + 0.45 * len(ys)) * len(engines)),
            squeeze=False,
        )
        for (ax_ok, ax_metric), engine in zip(axes, engines, strict=True):
            survival = np.full((len(ys), len(xs)), np.nan)
            value = np.full((len(ys), len(xs)), np.nan)
            marks_ok = [[""] * len(xs) for _ in ys]
            marks_metric = [[""] * len(xs) for _ in ys]
            cells: dict[tuple[int, int], list[Mapping[str, Any]]] = {}
            for r in group:
                if r["engine"] == engine and f"swept.{x_key}" in r and f"swept.{y_key}" in r:
                    cells.setdefault(
                        (ys.index(r[f"swept.{y_key}"]), xs.index(r[f"swept.{x_key}"])), []
                    ).append(r)
            for (i, j), runs in cells.items():
                ok = [r for r in runs if r.get("status") == "ok"]
                survival[i, j] = len(ok) / len(runs)
                failures = [r["status"] for r in runs if r.get("status") != "ok"]
                if failures:
                    marks_ok[i][j] = FAILURE_MARK.get(max(set(failures), key=failures.count), "?")
                if _not_held(runs):
                    marks_ok[i][j] += NOT_HELD
                    shown_not_held = True
                finite = [
                    r[metric]
                    for r in ok
                    if isinstance(r.get(metric), int | float) and math.isfinite(r[metric])
                ]
                if finite:
                    value[i, j] = float(np.median(finite))
                    marks_metric[i][j] = f"{value[i, j]:.2g}"
            ticks = {"xticks": [json_label(x) for x in xs], "yticks": [json_label(y) for y in ys]}
            _heatmap(
                ax_ok,
                survival,
                marks_ok,
                cmap="RdYlGn",
                norm=matplotlib.colors.Normalize(0.0, 1.0),
                label="share of seeds ok",
                **ticks,
            )
            _heatmap(
                ax_metric, value, marks_metric, cmap="viridis", norm=_rms_norm(value), label=metric, **ticks
            )
            for ax in (ax_ok, ax_metric):
                ax.set_xlabel(x_key)
                ax.set_ylabel(y_key)
            ax_ok.set_title(f"{engine}: survival")
            ax_metric.set_title(f"{engine}: median {metric.split('.')[-1]} (ok runs)")
        title = f"controller {kind}: " if kind else ""
        legend = MARKS_LEGEND + (NOT_HELD_LEGEND if shown_not_held else "")
        fig.suptitle(f"{title}survival over {x_key} × {y_key}\n" + legend)
        name = (
            f"map_{''.join(c if c.isalnum() or c in '._-' else '_' for c in kind)}.png" if kind else "map.png"
        )
        paths.append(_save(fig, out / name))
    return paths


def json_label(value: Any) -> str:
    """A swept value as an axis label."""
    return (
        f"{value:g}"
        if isinstance(value, float)
        else json.dumps(value)
        if isinstance(value, list)
        else str(value)
    )
