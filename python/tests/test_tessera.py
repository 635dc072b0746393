"""The Python package against the `tessera` command and VTK's own reader.

The scene is the README's: a 2D round cell relaxed for 0.05 s, then
compressed between two plates to 20% (about 7,000 steps, a few seconds).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import tessera

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "examples" / "scenes" / "round_cell_compression.json"


def command(*args: str) -> subprocess.CompletedProcess:
    """The `tessera` command of this checkout (built if it is not)."""
    return subprocess.run(
        ["cargo", "run", "--release", "--quiet", "-p", "tessera_cli", "--", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[tessera.Run, Path]:
    """The scene run by the package in this process, and by the command."""
    tmp = tmp_path_factory.mktemp("runs")
    ours = tessera.run(SCENE, tmp / "python", progress_every=None)
    command("run", str(SCENE), "--out", str(tmp / "command"), "--threads", "1", "--quiet")
    return ours, tmp / "command"


def test_a_run_in_process_is_the_command_s_run_bit_for_bit(runs: tuple[tessera.Run, Path]) -> None:
    ours, theirs = runs
    assert ours.summary["status"] == "done"
    for table in ["metrics.csv", "walls.csv", "force_displacement.csv", "cells.csv"]:
        assert (ours.path / table).read_bytes() == (theirs / table).read_bytes(), table
    frames = sorted(p.name for p in (theirs / "frames").iterdir())
    assert len(frames) == len(ours.frames) > 5
    for name in frames:
        assert (ours.path / "frames" / name).read_bytes() == (theirs / "frames" / name).read_bytes(), name
        assert (ours.path / "walls" / name).read_bytes() == (theirs / "walls" / name).read_bytes(), name
    theirs_summary = json.loads((theirs / "summary.json").read_text())
    assert ours.summary["metrics"] == theirs_summary["metrics"]
    assert ours.summary["steps"] == theirs_summary["steps"]


def test_tables_have_typed_columns(runs: tuple[tessera.Run, Path]) -> None:
    run = runs[0]
    metrics = run.metrics
    assert metrics["step"].dtype == "Int64" and metrics["phase"].dtype == "string"
    assert metrics["time_s"].dtype == np.float64 and metrics["seepage"].dtype == np.float64
    assert list(metrics["phase"].unique()) == ["relax", "compress"]
    # steps rise; the metrics interval is 50 steps
    assert (metrics["step"].diff().dropna() > 0).all()
    walls = run.walls
    assert set(walls["wall"]) == {"floor", "plate"} and walls["wall"].dtype == "string"
    force = run.force
    compress = force[force["wall"] == "plate"]
    # the plate travels 20% of the 15.3 um gap: 3.06 um at the end, within one step's travel (25 um/s x dt)
    assert compress["strain"].max() == pytest.approx(0.2, rel=0.01)
    assert compress["displacement_m"].max() == pytest.approx(0.2 * 15.3e-6, rel=0.01)
    cells = run.cells
    assert cells["cell"].dtype == "Int64" and cells["n_M"].dtype == "Int64"
    assert (cells["n_M"] > 100).all()


def test_frames_read_as_vtk_reads_them(runs: tuple[tessera.Run, Path]) -> None:
    vtk = pytest.importorskip("vtk", reason="VTK's reader is installed by the README's test command")
    from vtk.util.numpy_support import vtk_to_numpy

    run = runs[0]
    assert run.dimension == 2
    last = run.frame(-1)
    assert last.time == pytest.approx(run.summary["sim_time_s"], rel=1e-12)
    assert run.frames.times[-1] == last.time
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(run.path / "frames" / f"{len(run.frames) - 1:06d}.vtp"))
    reader.Update()
    poly = reader.GetOutput()
    points = vtk_to_numpy(poly.GetPoints().GetData())
    assert last.positions.shape == (poly.GetNumberOfPoints(), 2)
    np.testing.assert_array_equal(last.positions, points[:, :2])
    np.testing.assert_array_equal(last.radius, vtk_to_numpy(poly.GetPointData().GetArray("radius")))
    np.testing.assert_array_equal(last.cell_id, vtk_to_numpy(poly.GetPointData().GetArray("cell_id")))
    # kinds by name: the counts agree with the summary's
    names, counts = np.unique(last.kind, return_counts=True)
    assert dict(zip(names, counts.tolist())) == run.summary["particles"]["by_kind"]
    assert last.of_kind("M").sum() == run.summary["particles"]["by_kind"]["M"]
    # SI: a cell of 7.5 um radius, particles of 0.1-0.5 um radius
    assert np.abs(last.positions).max() < 10e-6 and 0.05e-6 < last.radius.min() < last.radius.max() < 1e-6
    # the walls at the frame's time: the plate has come down by 20% of the gap and the cell pushes it up
    floor, plate = last.walls
    assert (floor.name, plate.name) == ("floor", "plate")
    assert plate.point[1] == pytest.approx(7.65e-6 - 0.2 * 15.3e-6, rel=1e-3)
    assert plate.force[1] > 0 > floor.force[1]
    assert plate.outline.shape == (2, 3)


def test_a_scene_as_a_dict_with_overrides(tmp_path: Path) -> None:
    scene = json.loads(SCENE.read_text())
    run = tessera.run(scene, tmp_path / "dict", set={"protocol[1].stop.compression.strain": 0.05}, seed=7)
    assert run.summary["status"] == "done" and run.summary["seed"] == 7
    assert run.force["strain"].max() == pytest.approx(0.05, rel=0.01)
    assert run.provenance["sets"] == ["protocol[1].stop.compression.strain=0.05"]


def test_bad_input_raises_a_scene_error_naming_the_field(tmp_path: Path) -> None:
    scene = json.loads(SCENE.read_text())
    scene["walls"][1]["velocity"] = "fast"
    with pytest.raises(tessera.SceneError, match=r"walls\[1\]"):
        tessera.run(scene, tmp_path / "bad")
    with pytest.raises(tessera.SceneError, match="progress_every"):
        tessera.run(SCENE, tmp_path / "bad2", progress_every=0)
    assert "expected steps" in tessera.check(SCENE)
    assert "properties" in tessera.schema()


def test_ctrl_c_stops_the_run_cleanly_and_it_resumes(tmp_path: Path) -> None:
    out = tmp_path / "interrupted"
    script = (
        "import sys, tessera\n"
        f"tessera.run({str(SCENE)!r}, {str(out)!r}, set={{'protocol[0].stop.time': 0.3}}, progress_every=0.01)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    assert child.stderr is not None
    # wait until the run is under way (its first progress line), then press Ctrl-C
    for line in child.stderr:
        if "phase relax, step" in line:
            break
    child.send_signal(signal.SIGINT)
    _, rest = child.communicate(timeout=120)
    assert child.returncode != 0 and "KeyboardInterrupt" in rest, rest
    run = tessera.open_run(out)
    assert run.summary["status"] == "interrupted"
    assert (out / "checkpoint.json").is_file()
    stopped_at = run.summary["steps"]
    # continued, it finishes from where it stopped (the relaxation, 0.3 s, is some 12,000 steps)
    resumed = tessera.run(None, out, resume=out, progress_every=None)
    assert resumed.summary["status"] == "done" and resumed.summary["steps"] > stopped_at


def test_a_sweep_runs_and_reads_as_a_table(tmp_path: Path) -> None:
    spec = {
        "version": 1,
        "name": "strains",
        "scene": str(SCENE),
        "sets": ["protocol[0].stop.time=0.01"],
        "grid": [{"path": "protocol[1].stop.compression.strain", "label": "strain", "values": [0.02, 0.04]}],
    }
    file = tmp_path / "strains.sweep.json"
    file.write_text(json.dumps(spec))
    result = tessera.sweep(file, tmp_path / "sweep", jobs=1, progress_every=None)
    table = result.table
    assert list(table["run"]) == ["run_000", "run_001"]
    assert list(table["status"]) == ["done", "done"] and table["strain"].dtype == np.float64
    np.testing.assert_allclose(table["wall.plate.strain"], [0.02, 0.04], rtol=0.01)
    assert set(result.runs) == {"run_000", "run_001"}
    assert result.runs["run_001"].force["strain"].max() == pytest.approx(0.04, rel=0.01)
    assert isinstance(tessera.read_table(result.path / "sweep.csv"), pd.DataFrame)
