"""Paper-style figures of a run (Figs. 5-10): inputs, hitch angles, XY traces, tracking error.

Every figure overlays the engines that ran (kinematic solid, physics dashed),
with units on every axis. Matplotlib's non-interactive Agg back end is used,
so plotting needs no display.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from trailersim.scenario import Scenario
from trailersim.simulation import Trace

STYLE = {"kinematic": {"linestyle": "-"}, "physics": {"linestyle": "--"}}
DPI = 120
XY_STRIDE_S = 0.2  # [s] between the plotted points of the axle traces


def _axle_tracks(sc: Scenario, trace: Trace, stride: int) -> np.ndarray:
    """Axle midpoints of bodies 0..n over time, shape ``(m, n + 1, 2)`` (vectorised over rows)."""
    x0, y0, th0 = (trace.column(c)[::stride] for c in ("x0", "y0", "theta0"))
    phi = trace.columns_like("phi_")[::stride]
    thetas = np.column_stack([th0, th0[:, None] - np.cumsum(phi, axis=1)])
    pts = [np.column_stack([x0, y0])]
    for i in range(1, sc.vehicle.trailers + 1):
        r, f = sc.vehicle.hitch_rear_m[i - 1], sc.vehicle.hitch_front_m[i - 1]
        prev, th, th_prev = pts[-1], thetas[:, i], thetas[:, i - 1]
        pts.append(
            prev
            - r * np.column_stack([np.cos(th_prev), np.sin(th_prev)])
            - f * np.column_stack([np.cos(th), np.sin(th)])
        )
    return np.stack(pts, axis=1)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def write_plots(out_dir: str | Path, sc: Scenario, traces: Mapping[str, Trace]) -> list[Path]:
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
    span = np.ptp(np.vstack([path_xy, np.column_stack([tr.column("hinge_x"), tr.column("hinge_y")])]), axis=0)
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
