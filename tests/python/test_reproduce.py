"""`rsph reproduce` end to end on a tiny configuration (coarse lattice, short runs)."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import polars as pl
import pytest
from polars.testing import assert_frame_equal

from rsph.reproduce import PAPER_CASES, reproduce

# The coarsest lattice scenarios accept (d/dx = 10) and 0.06 s runs: the 5 cases and 2 x 2 sweep
# cases take seconds. The statements are then
# mostly "not measured" or "disagreed", which is what the test wants to see handled.
DX, T_END, VALUES = 0.02, 0.06, (1.3, 2.5)


@pytest.fixture(scope="module")
def local_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce") / "rep"
    reproduce(dx=DX, out=out, cores=2, _t_end=T_END, _sweep_values=VALUES)
    return out


def test_reproduce_writes_report_and_reuses_finished_cases(
    local_report: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = local_report
    report = out / "report.md"
    assert report == out / "report.md"
    text = report.read_text()
    html = (out / "report.html").read_text()
    for case in PAPER_CASES:
        meta = json.loads((out / "cases" / case / "meta.json").read_text())
        assert meta["status"] == "finished" and meta["t_end"] == T_END
    statements = json.loads((out / "statements.json").read_text())
    # one row per quantitative statement of docs/method.md §4, each with a verdict
    assert len(statements) >= 15
    assert {s["verdict"] for s in statements} <= {"agreed", "disagreed", "not measured"}
    assert "| Fig. 6 | vertical sweep |" in text and "Fig. 7" in text
    # symmetry holds at any resolution: u_x at the gauge stays at round-off
    gauge = next(s for s in statements if s["case"] == "single-gauge")
    assert gauge["verdict"] == "agreed", gauge
    assert html.count("data:image/png;base64,") >= 4
    for family in ("vertical", "horizontal"):
        assert (out / f"sweep-{family}" / "summary.parquet").exists()

    # A second call reuses every finished run: nothing is run again.
    stamps = {c: (out / "cases" / c / "meta.json").stat().st_mtime_ns for c in PAPER_CASES}
    start = time.perf_counter()
    reproduce(dx=DX, out=out, cores=2, _t_end=T_END, _sweep_values=VALUES)
    assert time.perf_counter() - start < 20
    # long-job lines: the 5 named and 2 x 2 sweep cases as one plan, then the solver time
    err = capsys.readouterr().err
    assert err.count(" of 9 started: ") == 9 and err.count(" of 9 done: ") == 9
    assert "9 cases in" in err and "total solver time" in err
    assert stamps == {c: (out / "cases" / c / "meta.json").stat().st_mtime_ns for c in PAPER_CASES}


def _statements(out: Path) -> list[dict[str, object]]:
    return json.loads((out / "statements.json").read_text())


def test_scheduler_gives_the_same_report(local_report: Path, tmp_path: Path) -> None:
    """`--scheduler ADDRESS`: the cases and sweep cases run on a dask cluster (two worker
    processes here) and the statements and metrics are those of the local run — bit for bit,
    as results do not depend on where or on how many threads a case runs."""
    distributed = pytest.importorskip(
        "dask.distributed", reason="dask.distributed not installed (pip install 'rsph[cluster]')"
    )
    out = tmp_path / "rep-dask"
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        reproduce(
            dx=DX,
            out=out,
            scheduler=cluster.scheduler_address,
            _t_end=T_END,
            _sweep_values=VALUES,
        )
    assert _statements(out) == _statements(local_report)
    for family in ("vertical", "horizontal"):
        name = f"sweep-{family}/summary.parquet"
        assert_frame_equal(pl.read_parquet(out / name), pl.read_parquet(local_report / name))
    for case in PAPER_CASES:
        meta = json.loads((out / "cases" / case / "meta.json").read_text())
        assert meta["status"] == "finished"
        energies = f"cases/{case}/energies.parquet"
        ours, local = (pl.read_parquet(root / energies) for root in (out, local_report))
        assert_frame_equal(ours, local)


def test_no_sweeps_reports_the_named_cases_only(local_report: Path, tmp_path: Path) -> None:
    out = tmp_path / "rep-named"
    shutil.copytree(local_report / "cases", out / "cases")  # reused, as a stopped run would be
    report = reproduce(dx=DX, out=out, sweeps=False, _t_end=T_END, _sweep_values=VALUES)
    assert not (out / "sweep-vertical").exists() and not (out / "sweep-horizontal").exists()
    local = [s for s in _statements(local_report) if "sweep" not in str(s["case"])]
    assert _statements(out) == local
    text = report.read_text()
    assert "--no-sweeps" in text and "Fig. 6 — vertical sweep" not in text
    # the warning names what is missing (it once counted "the 0 statements")
    assert "the statements of Figs. 6 and 7 are left out" in text
    assert "| Fig. 1 | single |" in text
    # one renderer: the HTML says everything the Markdown says (it lacked both of these)
    html = (out / "report.html").read_text()
    assert "The sweeps were not run" in html and "Qualitative statements" in html
    assert "nested two-layer splash" in html


def test_settings_are_applied_reported_and_guard_the_folder(
    local_report: Path, tmp_path: Path
) -> None:
    """`reproduce(settings=...)` (`rsph reproduce --set`) runs every case with them and says so
    in the report; a folder of another set-up is refused before any case runs."""
    from rsph import ConfigError

    stamps = {c: (local_report / "cases" / c / "meta.json").stat().st_mtime_ns for c in PAPER_CASES}
    with pytest.raises(ConfigError, match=r"cannot reuse .*single.*'shifting'"):
        reproduce(dx=DX, out=local_report, settings={"shifting": "sun2017"}, _t_end=T_END)
    with pytest.raises(ValueError, match="'dx' cannot be set for every case"):
        reproduce(dx=DX, out=tmp_path / "never", settings={"dx": 0.01}, _t_end=T_END)
    assert not (tmp_path / "never").exists()
    assert stamps == {
        c: (local_report / "cases" / c / "meta.json").stat().st_mtime_ns for c in PAPER_CASES
    }

    out = tmp_path / "shifted"
    report = reproduce(dx=DX, out=out, sweeps=False, settings={"shifting": "sun2017"}, _t_end=0.02)
    for case in PAPER_CASES:
        meta = json.loads((out / "cases" / case / "meta.json").read_text())
        assert meta["scenario"]["shifting"] == "sun2017", case
    text = report.read_text()
    assert "at dx = 0.02 m, shifting = sun2017" in text
    assert "Every case ran with `shifting = 'sun2017'`" in text
    assert "shifting = sun2017" in (out / "report.html").read_text()
