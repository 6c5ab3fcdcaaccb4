"""Sweeps: local processes and a Dask cluster give the same summary; finished cases are skipped."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import polars as pl
import pytest
from polars.testing import assert_frame_equal

import rsph
from rsph.sweep import FIGURES, SUMMARY_METRICS, cli_sweep, sweep

# Tiny cases: coarse lattice, drops released low so that they hit the pool within t_end.
TINY = dict(h_plus=0.7, dx=0.02, t_end=0.12)
VALUES = [1.3, 2.5]


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pl.DataFrame]:
    out = tmp_path_factory.mktemp("sweep") / "local"
    summary = sweep("horizontal", VALUES, out=out, cores=2, **TINY)
    return out, summary


def test_local_sweep_outputs(local_sweep: tuple[Path, pl.DataFrame]) -> None:
    out, summary = local_sweep
    assert summary.get_column("value").to_list() == VALUES
    for name in SUMMARY_METRICS:
        assert f"{name}_max" in summary.columns and f"t_{name}_max" in summary.columns
    assert_frame_equal(pl.read_parquet(out / "summary.parquet"), summary)
    metrics = pl.read_parquet(out / "metrics.parquet")
    assert set(metrics.get_column("value").unique().to_list()) == set(VALUES)
    assert (metrics.get_column("status") == "finished").all()
    assert metrics.get_column("dx").unique().to_list() == [TINY["dx"]]
    assert (out / FIGURES["horizontal"][1]).stat().st_size > 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["s_l_1.30", "s_l_2.50"]
    # The drops did hit the pool in this short run: they joined the main body.
    impact = metrics.group_by("value").agg(pl.col("n_main").max() > pl.col("n_main").min())
    assert impact.get_column("n_main").all()


def test_restart_skips_finished_cases(local_sweep: tuple[Path, pl.DataFrame]) -> None:
    out, summary = local_sweep
    marks = {p: p.stat().st_mtime_ns for p in out.glob("s_l_*/metrics.parquet")}
    again = sweep("horizontal", VALUES, out=out, cores=2, **TINY)
    assert_frame_equal(again, summary)
    assert {p: p.stat().st_mtime_ns for p in marks} == marks


def test_stopped_case_resumes_to_the_same_metrics(
    local_sweep: tuple[Path, pl.DataFrame], tmp_path: Path
) -> None:
    out, summary = local_sweep
    # A case folder without its metrics.parquet is unfinished: the sweep resumes it.
    copy = tmp_path / "copy"
    for case in ("s_l_1.30", "s_l_2.50"):
        shutil.copytree(out / case, copy / case)
    (copy / "s_l_1.30" / "metrics.parquet").unlink()
    again = sweep("horizontal", VALUES, out=copy, cores=1, **TINY)
    assert_frame_equal(again, summary)


def test_dask_cluster_gives_the_same_summary(
    local_sweep: tuple[Path, pl.DataFrame], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    distributed = pytest.importorskip(
        "dask.distributed", reason="dask.distributed not installed (pip install 'rsph[cluster]')"
    )
    _, summary = local_sweep
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        on_dask = sweep(
            "horizontal", VALUES, out=tmp_path / "dask", scheduler=cluster.scheduler_address, **TINY
        )
    assert_frame_equal(pl.read_parquet(tmp_path / "dask" / "summary.parquet"), summary)
    assert_frame_equal(on_dask, summary)
    err = capsys.readouterr().err
    n = len(VALUES)
    assert err.count(f" of {n} submitted: horizontal s_l+ = ") == n
    assert err.count(f" of {n} done: ") == n and "total solver time" in err


def test_cli_sweep(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = argparse.Namespace(
        family="vertical",
        values="1.3",
        h_plus=0.7,
        dx=0.02,
        t_end=0.05,
        out=str(tmp_path / "cli"),
        cores=1,
        workers_deprecated=None,
        scheduler=None,
    )
    assert cli_sweep(args) == 0
    assert "H_c_plus_max" in capsys.readouterr().out
    assert (tmp_path / "cli" / "summary.parquet").exists()
    assert (tmp_path / "cli" / FIGURES["vertical"][1]).exists()
    bad = argparse.Namespace(**{**vars(args), "values": "1.3,abc"})
    assert cli_sweep(bad) == 2
    bad = argparse.Namespace(**{**vars(args), "family": "diagonal"})
    assert cli_sweep(bad) == 2
    assert "family" in capsys.readouterr().err


def test_rsph_sweep_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from rsph.cli import main

    argv = ["sweep", "vertical", "--values", "1.3", "--h-plus", "0.7", "--dx", "0.02"]
    argv += ["--t-end", "0.04", "--out", str(tmp_path / "cmd"), "--cores", "1"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "sweep of 1 cases" in captured.out
    # long-job progress: case k of N, and the total solver time at the end
    assert "rsph: case 1 of 1 started: vertical s_h+ = 1.3 (1 thread)" in captured.err
    assert "rsph: case 1 of 1 done: vertical s_h+ = 1.3" in captured.err
    assert "total solver time" in captured.err
    assert pl.read_parquet(tmp_path / "cmd" / "summary.parquet").height == 1


def test_sweep_is_exported() -> None:
    assert rsph.sweep is sweep


def test_settings_reach_every_case_and_a_changed_setup_is_refused(
    local_sweep: tuple[Path, pl.DataFrame], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`--set` applies to every case of a sweep and is recorded in each meta.json; a sweep into
    a folder that holds cases of another set-up is refused before any case runs (it once
    reported the old cases as the new ones)."""
    import json

    from rsph.cli import main

    out = tmp_path / "shifted"
    argv = ["sweep", "vertical", "--values", "1.3", "--h-plus", "0.7", "--dx", "0.02"]
    argv += ["--t-end", "0.02", "--out", str(out), "--cores", "1"]
    assert main([*argv, "--set", "shifting=sun2017", "--set", "shifting_r=0.1"]) == 0
    meta = json.loads((out / "s_h_1.30" / "meta.json").read_text())
    assert meta["scenario"]["shifting"] == "sun2017" and meta["scenario"]["shifting_r"] == 0.1
    capsys.readouterr()
    # the same folder without the settings: refused, naming the parameter and both values
    mark = (out / "s_h_1.30" / "metrics.parquet").stat().st_mtime_ns
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "cannot reuse" in err and "'shifting' ('sun2017' there, 'none' now)" in err, err
    assert (out / "s_h_1.30" / "metrics.parquet").stat().st_mtime_ns == mark
    # another dx into a finished sweep's folder: refused the same way, nothing rerun
    local, _ = local_sweep
    marks = {p: p.stat().st_mtime_ns for p in local.glob("s_l_*/metrics.parquet")}
    with pytest.raises(rsph.ConfigError, match=r"cannot reuse .*'dx' \(0\.02 there, 0\.01 now"):
        sweep("horizontal", VALUES, out=local, **{**TINY, "dx": 0.01})
    assert {p: p.stat().st_mtime_ns for p in marks} == marks
    # bad settings: named, before anything is made
    fresh = tmp_path / "never"
    with pytest.raises(
        ValueError, match=r"'dx' cannot be set for every case: it is the argument dx \(--dx\)"
    ):
        sweep("vertical", [1.3], out=fresh, settings={"dx": 0.01}, **TINY)
    with pytest.raises(rsph.ConfigError, match="shifting"):
        sweep("vertical", [1.3], out=fresh, settings={"shifting": "sideways"}, **TINY)
    with pytest.raises(rsph.ConfigError, match="unknown parameter 'shifitng'"):
        sweep("vertical", [1.3], out=fresh, settings={"shifitng": "sun2017"}, **TINY)
    assert not fresh.exists()
    assert main([*argv[:-4], "--out", str(fresh), "--set", "shifting"]) == 2
    assert "--set expects KEY=VALUE" in capsys.readouterr().err
