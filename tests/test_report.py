"""Seeing a run: the rerun recording read back, the report page rendered by headless Chromium, the
failures of a batch on video."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import matplotlib.image
import numpy as np
import pyarrow.parquet as pq
import pytest

from trailersim.cli import main
from trailersim.outputs.files import read_trace_csv

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="no headless Chromium (.ci/run installs it)")


def chromium(*args: str, timeout: float = 120.0) -> str:
    out = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=True,
    )
    return out.stdout


def rendered_dom(page) -> str:
    """The page's DOM after its scripts ran and its media loaded (or failed to)."""
    return chromium("--virtual-time-budget=10000", "--dump-dom", page.resolve().as_uri())


def media_counts(dom: str) -> tuple[int, int, int]:
    """(loaded, broken, pending) as the page counted them on its body."""
    m = re.search(r'data-media="(\d+) ok, (\d+) broken, (\d+) pending"', dom)
    assert m, "the page did not count its media"
    return int(m[1]), int(m[2]), int(m[3])


def table_rows(dom: str, table_id: str) -> int:
    body = re.search(rf'<table id="{table_id}">.*?<tbody>(.*?)</tbody>', dom, re.S)
    assert body, f"no table {table_id}"
    return body[1].count("<tr")


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A short run of both engines with plots, a video, a recording and the report."""
    out = tmp_path_factory.mktemp("run") / "circle"
    code = main(
        [
            "run",
            "scenarios/circle_r2.toml",
            "--duration",
            "6",
            "--out",
            str(out),
            "--plots",
            "--video",
            "--rerun",
            "--report",
            "--quiet",
        ]
    )
    assert code == 0
    return out


def test_the_recording_holds_each_engines_error_and_hitch_angles_as_the_csv(run_folder):
    from trailersim.outputs.recording import read_scalars

    series = read_scalars(run_folder / "run.rrd")
    for engine in ("kinematic", "physics"):
        columns, data = read_trace_csv(run_folder / f"{engine}.csv")
        for name in ("err_m", "phi_1", "phi_2", "phi_3"):
            t, values = series[f"/{engine}/{name}"]
            np.testing.assert_array_equal(values, data[:, columns.index(name)])
            np.testing.assert_allclose(t, data[:, 0], atol=1e-9)  # on the simulation clock (ns ticks)
        assert {f"/{engine}/{c}" for c in columns if c != "t"} <= set(series)


def test_the_recording_poses_every_body_on_its_axle(run_folder):
    """The bodies' boxes at the last step: the robot's centre is its axle moved by (front − rear) / 2."""
    from rerun.chunk import RrdReader

    from trailersim.scenario import load_scenario

    sc = load_scenario("scenarios/circle_r2.toml")
    columns, data = read_trace_csv(run_folder / "physics.csv")
    centres = []
    for chunk in RrdReader(str(run_folder / "run.rrd")).stream():
        batch = chunk.to_record_batch()
        if str(chunk.entity_path) == "/physics/bodies" and "Boxes3D:centers" in batch.schema.names:
            centres += batch.column("Boxes3D:centers").to_pylist()
    assert len(centres) == len(data)
    last = np.array(centres[-1])
    assert last.shape == (sc.vehicle.trailers + 1, 3)
    x0, y0, th0 = (data[-1, columns.index(c)] for c in ("x0", "y0", "theta0"))
    fp = sc.footprints[0]
    shift = 0.5 * (fp.front_m - fp.rear_m)
    np.testing.assert_allclose(last[0, :2], [x0 + shift * np.cos(th0), y0 + shift * np.sin(th0)], atol=1e-6)


def test_rerun_without_the_package_is_bad_input_naming_the_extra(monkeypatch, tmp_path, capsys):
    import builtins

    real_import = builtins.__import__

    def no_rerun(name, *args, **kwargs):
        if name == "rerun" or name.startswith("rerun."):
            raise ImportError("no rerun")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rerun)
    out = tmp_path / "r"
    assert main(["run", "scenarios/circle_r2.toml", "--rerun", "--out", str(out), "--quiet"]) == 2
    assert "trailersim[view]" in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())  # checked before the run: nothing written


@needs_chromium
def test_the_run_report_renders_with_every_image_and_the_video(run_folder, tmp_path):
    page = run_folder / "report.html"
    dom = rendered_dom(page)
    plots = len(list((run_folder / "plots").glob("*.png")))
    assert media_counts(dom) == (plots + 1, 0, 0)  # the plots and the video
    summary = json.loads((run_folder / "summary.json").read_text())
    from trailersim.outputs.tables import flatten

    figures: dict = {}
    for s in summary["engines"].values():
        flatten("", s, figures)
    assert table_rows(dom, "summary") == len(figures)
    shot = tmp_path / "shot.png"
    chromium("--window-size=1000,1400", f"--screenshot={shot}", page.resolve().as_uri())
    image = matplotlib.image.imread(shot)[..., :3]
    assert image.std() > 0.05  # not a blank page
    assert (image.min(axis=2) < 0.5).mean() > 0.01  # text and lines drawn on it


@needs_chromium
def test_the_report_marks_a_referenced_file_that_is_missing(run_folder, tmp_path):
    folder = tmp_path / "moved"
    shutil.copytree(run_folder, folder)
    assert main(["report", str(folder)]) == 0
    (folder / "video.mp4").unlink()
    dom = rendered_dom(folder / "report.html")
    _loaded, broken, pending = media_counts(dom)
    assert (broken, pending) == (1, 0)
    assert "missing or unreadable: video.mp4" in dom


def test_report_of_a_folder_that_is_no_run_is_bad_input(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path) in err and "summary.json" in err
    assert not (tmp_path / "report.html").exists()


@needs_chromium
def test_a_batch_with_a_failure_gets_its_video_and_a_report_row_per_run(tmp_path):
    """A two-run sweep (one radius too tight: a jackknife), kinematic: one failure video, and the
    report's table has a row per run and engine."""
    sweep = tmp_path / "radii.toml"
    sweep.write_text(
        'base = "{}"\nengines = ["kinematic"]\n[set]\nduration_s = 80.0\n[grid]\n"path.radius_m" = [2.0, 0.9]\n'.format(
            shutil.os.getcwd() + "/scenarios/circle_r2.toml"
        )
    )
    out = tmp_path / "batch"
    assert (
        main(["batch", str(sweep), "--out", str(out), "--workers", "1", "--video", "--report", "--quiet"])
        == 0
    )
    rows = pq.read_table(out / "results.parquet").to_pylist()
    failed = [r for r in rows if r["status"] == "jackknife"]
    assert len(rows) == 2 and len(failed) == 1
    videos = sorted((out / "videos").glob("*.mp4"))
    assert [v.stem for v in videos] == [failed[0]["run_id"]]
    dom = rendered_dom(out / "report.html")
    assert table_rows(dom, "runs") == len(rows)
    pictures = len(list(out.glob("*.png")))
    assert media_counts(dom) == (pictures + 1, 0, 0)


def test_failure_videos_are_capped(tmp_path):
    from trailersim.runs.failures import failed_runs
    from trailersim.runs.sweep import RunSpec

    specs = [RunSpec(run_id=f"r{i}", scenario="x.toml", overrides={}) for i in range(5)]
    rows = [
        {"run_id": f"r{i}", "status": s}
        for i, s in enumerate(["ok", "jackknife", "error", "collision", "lost_track"])
    ]
    assert [s.run_id for s in failed_runs(specs, rows)] == ["r1", "r3", "r4"]  # errors have no video
    assert (
        main(["batch", "scenarios/circle_r2.toml", "--video", "--videos", "0", "--out", str(tmp_path)]) == 2
    )
