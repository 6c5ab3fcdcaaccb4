"""Run folders: every file is written and opens with a standard reader; a run interrupted by
Ctrl-C or killed outright resumes to exactly the state of an uninterrupted run."""

from __future__ import annotations

import base64
import json
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from PIL import Image

import rsph
from rsph.cli import main
from rsph.io import SNAPSHOT_SCHEMA
from rsph.run import ENERGY_SCHEMA, PROBE_SCHEMA

VTK_DTYPES = {"Float64": np.float64, "Int64": np.int64, "UInt8": np.uint8}


def read_vtu(path: Path) -> dict[str, np.ndarray]:
    """Independent VTU reader: XML + base64 inline binary with UInt64 byte-count headers."""
    root = ET.parse(path).getroot()
    assert root.get("type") == "UnstructuredGrid" and root.get("header_type") == "UInt64"
    out = {}
    for arr in root.iter("DataArray"):
        raw = base64.b64decode(arr.text.strip())
        nbytes = int(np.frombuffer(raw[:8], dtype="<u8")[0])
        values = np.frombuffer(raw[8 : 8 + nbytes], dtype=np.dtype(VTK_DTYPES[arr.get("type")]))
        assert len(raw) == 8 + nbytes
        ncomp = int(arr.get("NumberOfComponents", "1"))
        out[arr.get("Name") or "Points"] = values.reshape(-1, ncomp) if ncomp > 1 else values
    piece = root.find("UnstructuredGrid/Piece")
    assert int(piece.get("NumberOfPoints")) == len(out["Points"])
    return out


def test_cli_run_single_writes_every_file(tmp_path, capsys):
    out = tmp_path / "single"
    argv = ["run", "single", "--dx", "0.02", "--t-end", "0.4", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    stdout = capsys.readouterr().out
    assert f"figures (1) in {out / 'figures'}" in stdout

    meta = json.loads((out / "meta.json").read_text())
    assert meta["status"] == "finished" and meta["case"] == "single"
    assert meta["rsph_version"] == rsph.__version__
    for key in (
        "started_at",
        "finished_at",
        "steps",
        "wall_time_s",
        "particle_steps_per_s",
        "threads",
        "figure_times",
        "drops",
        "tank",
        "damping",
        "command",
    ):
        assert meta[key] is not None, key
    params = meta["parameters"]
    for key in (
        "dx",
        "h",
        "c0",
        "delta",
        "alpha",
        "cfl",
        "cfl_force",
        "h_factor",
        "rho0",
        "gravity",
        "wall_slip",
        "clamp_wall_pressure",
        "u_impact",
        "c0_rule",
    ):
        assert key in params, key
    assert params["c0"] == pytest.approx(31.3209, abs=1e-4) and params["h"] == 0.04
    analysis = meta["analysis"]
    assert analysis == {
        "surface_level": 1.0,
        "axis_x": 1.0,
        "d": 0.2,
        "dx": 0.02,
        "damping": [
            {"wall": "left", "face": 0.0, "thickness": 0.1, "beta": 100.0},
            {"wall": "right", "face": 2.0, "thickness": 0.1, "beta": 100.0},
            {"wall": "bottom", "face": 0.0, "thickness": 0.1, "beta": 100.0},
        ],
        "tank": {"width": 2.0, "depth": 1.0},
    }
    assert meta["sim_time"] >= 0.4 and meta["steps"] > 1000

    index = json.loads((out / "snapshots" / "index.json").read_text())
    files = sorted((out / "snapshots").glob("[0-9]*.parquet"))
    assert [f.name for f in files] == [e["file"] for e in index]
    assert len(index) == 21  # t = 0, 0.02, ..., 0.4
    n_fluid = meta["n_fluid"]
    for entry, f in zip(index, files, strict=True):
        frame = pl.read_parquet(f)
        assert frame.schema == pl.Schema(SNAPSHOT_SCHEMA)
        assert frame.height == n_fluid and frame["t"].n_unique() == 1
        assert frame["t"][0] == entry["t"]
    assert index[-1]["t"] >= 0.4 and "end" in index[-1]["reason"]
    walls = pl.read_parquet(out / "snapshots" / "walls.parquet")
    assert walls.columns == ["x", "y"] and walls.height == meta["n_wall"]

    pvd = ET.parse(out / "particles.pvd").getroot()
    datasets = pvd.findall("Collection/DataSet")
    assert [float(d.get("timestep")) for d in datasets] == [e["t"] for e in index]
    last = read_vtu(out / datasets[-1].get("file"))
    frame = pl.read_parquet(files[-1])
    np.testing.assert_array_equal(last["Points"][:, 0], frame["x"].to_numpy())
    np.testing.assert_array_equal(last["Points"][:, 1], frame["y"].to_numpy())
    np.testing.assert_array_equal(last["p"], frame["p"].to_numpy())
    np.testing.assert_array_equal(last["velocity"][:, 1], frame["v"].to_numpy())
    np.testing.assert_array_equal(last["id"], frame["id"].to_numpy())
    assert read_vtu(out / "vtk" / "walls.vtu")["Points"].shape == (meta["n_wall"], 3)

    energies = pl.read_parquet(out / "energies.parquet")
    assert energies.schema == pl.Schema(ENERGY_SCHEMA) and energies.height == 81
    assert energies["kinetic"][-1] > energies["kinetic"][0]  # the drop fell
    probes = pl.read_parquet(out / "probes.parquet")
    assert probes.schema == pl.Schema(PROBE_SCHEMA) and probes.height == 0  # no probes

    with Image.open(out / "figures" / "single_final.png") as img:
        assert img.format == "PNG" and img.size[0] > 500 and img.size[1] > 300
    assert not list(out.rglob(".*.tmp"))  # no temporary file left behind

    # `rsph plot` redraws the figures of the finished run
    (out / "figures" / "single_final.png").unlink()
    assert main(["plot", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out / "figures" / "single_final.png")


def test_gauge_case_samples_probe_and_draws_its_history(tmp_path):
    sc = rsph.scenarios.get("single-gauge", dx=0.025)
    result = rsph.run(sc, tmp_path / "g", t_end=0.05, threads=2, progress=False)
    probes = pl.read_parquet(Path(result) / "probes.parquet")
    assert probes["probe"].unique().to_list() == [0]
    assert probes.height == 26  # every 0.002 s from 0 to 0.05
    assert (probes["x"] == 1.0).all() and (probes["y"] == 0.5).all()
    # hydrostatic at 0.5 m depth, and u_x = 0 on the symmetry axis
    assert probes["p"][0] == pytest.approx(1000 * 9.81 * 0.5, rel=0.02)
    assert probes["u"].abs().max() < 1e-9
    with Image.open(Path(result) / "figures" / "gauge.png") as img:
        assert img.format == "PNG"


CASE = ["run", "single", "--dx", "0.02", "--t-end", "0.2", "--output-every", "0.01", "--quiet"]


def start(out: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "rsph.cli", *CASE, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_snapshots(out: Path, count: int, proc: subprocess.Popen[str]) -> None:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            if len(json.loads((out / "snapshots" / "index.json").read_text())) >= count:
                return
        except (OSError, ValueError):
            pass
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("no snapshots appeared")


def assert_same_run(a: Path, b: Path) -> None:
    ia = [e for e in json.loads((a / "snapshots/index.json").read_text())]
    ib = [e for e in json.loads((b / "snapshots/index.json").read_text())]
    keep = lambda idx: [(e["t"], e["n_steps"]) for e in idx if e["reason"] != "interrupt"]  # noqa: E731
    assert keep(ia) == keep(ib)
    fa = pl.read_parquet(a / "snapshots" / ia[-1]["file"])
    fb = pl.read_parquet(b / "snapshots" / ib[-1]["file"])
    assert fa.equals(fb)  # bitwise: every float64 of every particle
    assert pl.read_parquet(a / "energies.parquet").equals(pl.read_parquet(b / "energies.parquet"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "run"
    assert main([*CASE, "--out", str(out)]) == 0
    return out


def test_ctrl_c_then_resume_equals_an_uninterrupted_run(tmp_path, reference):
    out = tmp_path / "run"
    proc = start(out)
    wait_for_snapshots(out, 5, proc)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    hint = stderr.strip().splitlines()[-1]
    assert hint == (
        f"rsph: interrupted; last state saved in {out}/snapshots. Resume with: rsph "
        + " ".join([*CASE, "--out", str(out), "--resume"])
    )
    meta = json.loads((out / "meta.json").read_text())
    assert meta["status"] == "interrupted"
    index = json.loads((out / "snapshots/index.json").read_text())
    assert index[-1]["reason"].endswith("interrupt") and index[-1]["t"] < 0.2
    assert main([*CASE, "--out", str(out), "--resume"]) == 0
    assert json.loads((out / "meta.json").read_text())["status"] == "finished"
    assert_same_run(reference, out)


def test_sigkill_leaves_readable_snapshots_and_resumes_exactly(tmp_path, reference):
    out = tmp_path / "run"
    proc = start(out)
    wait_for_snapshots(out, 6, proc)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    files = sorted((out / "snapshots").glob("*.parquet"))
    assert len(files) >= 7  # walls + six snapshots at least
    for f in files:
        assert pl.read_parquet(f).height > 0
    json.loads((out / "meta.json").read_text())
    json.loads((out / "snapshots/index.json").read_text())
    assert main([*CASE, "--out", str(out), "--resume"]) == 0
    assert_same_run(reference, out)


def test_resume_refuses_a_different_scenario(tmp_path, reference):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(reference, out)
    with pytest.raises(rsph.ConfigError) as err:
        rsph.run(rsph.scenarios.get("single", dx=0.02, alpha=0.05), out, resume=True)
    assert str(err.value) == (
        f"cannot resume {out}: it was run with a different 'alpha' (0.02 there, 0.05 now)"
    )


def test_vtu_opens_in_meshio(tmp_path):
    """A third-party VTK reader opens our VTU (skipped where meshio is not installed)."""
    meshio = pytest.importorskip("meshio")
    rsph.run(
        rsph.scenarios.get("single", dx=0.02),
        tmp_path / "r",
        t_end=0.005,
        threads=1,
        progress=False,
        figures=False,
    )
    mesh = meshio.read(tmp_path / "r" / "vtk" / "000001.vtu")
    frame = pl.read_parquet(tmp_path / "r" / "snapshots" / "000001.parquet")
    np.testing.assert_array_equal(mesh.points[:, :2], frame.select("x", "y").to_numpy())
    np.testing.assert_array_equal(mesh.point_data["p"].ravel(), frame["p"].to_numpy())
    assert mesh.cells_dict["vertex"].shape == (frame.height, 1)
