"""Figures: a run's paper-style plots (Figs. 5-10) and a batch's metric against a swept key.

A run's figures (:func:`write_plots`: inputs, hitch angles, XY traces,
tracking error) overlay the engines that ran (kinematic solid, physics
dashed), with units on every axis. Matplotlib's non-interactive Agg back end
is used, so plotting needs no display.
"""

from __future__ import annotations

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
from trailersim.kinematics.chain import axle_positions, headings_from_hitch
from trailersim.scenario import Scenario

STYLE = {Engine.KINEMATIC: {"linestyle": "-"}, Engine.PHYSICS: {"linestyle": "--"}}
DPI = 120
XY_STRIDE_S = 0.2  # [s] between the plotted points of the axle traces


def _axle_tracks(sc: Scenario, trace: Trace, stride: int) -> np.ndarray:
    """Axle midpoints of bodies 0..n every ``stride`` rows, shape ``(m, n + 1, 2)``."""
    x0, y0, th0 = (trace.column(c)[::stride] for c in ("x0", "y0", "theta0"))
    phi = trace.columns_like("phi_")[::stride]
    return np.array(
        [
            axle_positions(sc.vehicle, x, y, headings_from_hitch(th, p))
            for x, y, th, p in zip(x0.tolist(), y0.tolist(), th0.tolist(), phi.tolist(), strict=True)
        ]
    ).reshape(len(x0), sc.vehicle.trailers + 1, 2)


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


def plot_metric(out: Path, rows: Sequence[Mapping[str, Any]], metric: str, key: str) -> Path:
    """Mean (and min–max over the other swept values and seeds) of ``metric`` against swept ``key``."""
    col = f"swept.{key}"
    fig, ax = plt.subplots(figsize=(7, 4))
    for engine in sorted({r["engine"] for r in rows}):
        pts: dict[Any, list[float]] = {}
        for r in rows:
            v = r.get(metric)
            if r["engine"] == engine and col in r and isinstance(v, int | float) and math.isfinite(v):
                pts.setdefault(r[col], []).append(float(v))
        if not pts:
            continue
        xs = sorted(pts)
        mean = [np.mean(pts[x]) for x in xs]
        lo = [np.min(pts[x]) for x in xs]
        hi = [np.max(pts[x]) for x in xs]
        positions = xs if all(isinstance(x, int | float) for x in xs) else list(range(len(xs)))
        ax.plot(positions, mean, marker="o", label=engine)
        ax.fill_between(positions, lo, hi, alpha=0.2)
        if positions is not xs:
            ax.set_xticks(positions, [str(x) for x in xs])
    ax.set_xlabel(key)
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} against {key} (line: mean; band: min-max)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = out / f"plot_{metric.replace('.', '_')}_vs_{key.replace('.', '_')}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
