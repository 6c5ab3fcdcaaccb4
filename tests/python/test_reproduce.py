"""`rsph reproduce` end to end on a tiny configuration (coarse lattice, short runs)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from rsph.reproduce import PAPER_CASES, reproduce

# The coarsest lattice scenarios accept (d/dx = 10) and 0.06 s runs: the 5 cases and 2 x 2 sweep
# cases take seconds. The statements are then
# mostly "not measured" or "disagreed", which is what the test wants to see handled.
DX, T_END, VALUES = 0.02, 0.06, (1.3, 2.5)


def test_reproduce_writes_report_and_reuses_finished_cases(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    report = reproduce(dx=DX, out=out, workers=2, _t_end=T_END, _sweep_values=VALUES)
    assert report == out / "report.md"
    text = report.read_text()
    html = (out / "report.html").read_text()
    for case in PAPER_CASES:
        meta = json.loads((out / "cases" / case / "meta.json").read_text())
        assert meta["status"] == "finished" and meta["t_end"] == T_END
    statements = json.loads((out / "statements.json").read_text())
    # one row per quantitative statement of SPEC §4, each with a verdict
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
    reproduce(dx=DX, out=out, workers=2, _t_end=T_END, _sweep_values=VALUES)
    assert time.perf_counter() - start < 20
    assert stamps == {c: (out / "cases" / c / "meta.json").stat().st_mtime_ns for c in PAPER_CASES}
