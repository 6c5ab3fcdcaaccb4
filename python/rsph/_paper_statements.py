"""The paper's statements (docs/method.md §4), each measured on our runs and judged, and the report.

Every statement is a :class:`Statement` row: what the paper says, how we measure it, our value,
and a verdict — ``agreed``, ``disagreed`` (with the difference) or ``not measured`` (the run
ended before the time the statement is about). Qualitative statements (a "nested two-layer
splash") are not judged here; the report shows our figure at the paper's time next to them.

Metrics come from :func:`rsph.metrics.impact_metrics` (docs/method.md §5); a metric "at time t"
is read on the first snapshot at or after t (every figure time has its own snapshot).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from . import io
from ._core import cluster_labels
from ._report import Alert, Block, Figure, Heading, Table, Text, to_html, to_markdown
from .metrics import impact_metrics

__all__ = ["Statement", "evaluate", "write_report"]

_NA = "not measured"


@dataclass(frozen=True)
class Statement:
    figure: str
    case: str
    paper: str
    measured_as: str
    ours: str
    verdict: str
    difference: str


def _at(series: pl.DataFrame, t: float, column: str) -> float | None:
    rows = series.filter(pl.col("t") >= t - 1e-9).sort("t")
    if rows.height == 0:
        return None
    value = rows[column][0]
    return None if value is None else float(value)


def _fmt(value: float | None, digits: int = 2) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _near(
    figure: str,
    case: str,
    paper: str,
    measured_as: str,
    ours: float | None,
    target: float,
    tolerance: float,
    unit: str = "",
) -> Statement:
    """Agreed when ``|ours − target| ≤ tolerance``."""
    if ours is None or not math.isfinite(ours):
        return Statement(figure, case, paper, measured_as, "–", _NA, "")
    diff = ours - target
    verdict = "agreed" if abs(diff) <= tolerance else "disagreed"
    return Statement(
        figure,
        case,
        paper,
        f"{measured_as} (agreed within ±{tolerance:g}{unit})",
        f"{ours:.3g}{unit}",
        verdict,
        f"{diff:+.3g}{unit}",
    )


def _check(
    figure: str, case: str, paper: str, measured_as: str, ours: str, ok: bool | None, diff: str
) -> Statement:
    verdict = _NA if ok is None else ("agreed" if ok else "disagreed")
    return Statement(figure, case, paper, measured_as, ours, verdict, diff)


def _metrics(folder: Path) -> pl.DataFrame:
    return impact_metrics(folder)


def _meta(folder: Path) -> dict[str, Any]:
    return io.read_meta(folder)


def _frame_at(folder: Path, t: float) -> pl.DataFrame | None:
    entry = next((e for e in io.read_index(folder) if e["t"] >= t - 1e-9), None)
    return None if entry is None else io.read_snapshot(folder / "snapshots" / entry["file"])


def _surface_profile(frame: pl.DataFrame, dx: float) -> pl.DataFrame:
    """Top of the liquid (centre + dx/2) in each dx-wide column of x."""
    return (
        frame.with_columns((pl.col("x") / dx).floor().alias("col"))
        .group_by("col")
        .agg((pl.col("y").max() + dx / 2).alias("top"))
        .with_columns(((pl.col("col") + 0.5) * dx).alias("x"))
        .sort("x")
    )


def _crests(frame: pl.DataFrame, dx: float, level: float) -> tuple[float | None, float | None]:
    """Inner and outer of the two highest crests of the main body's surface left of x = 1.

    The surface is the top of each dx-wide column (outside the 0.1 m damping zone and the
    jet strip); a crest is a column at least as high as the two on either side and more than
    3 dx above ``level``; crests closer than 0.08 m are one crest (its highest column).
    """
    pos = np.ascontiguousarray(frame.select("x", "y").to_numpy(), dtype=np.float64)
    labels = cluster_labels(pos, 1.5 * dx).astype(np.int64)
    main = frame.filter(pl.Series(labels == np.bincount(labels).argmax()))
    part = main.filter((pl.col("x") > 0.1) & (pl.col("x") < 1.0 - 3 * dx))
    profile = _surface_profile(part, dx)
    x, top = profile["x"].to_numpy(), profile["top"].to_numpy()
    peaks = [
        i
        for i in range(len(x))
        if top[i] > level + 3 * dx and top[i] >= top[max(0, i - 2) : i + 3].max()
    ]
    merged: list[int] = []
    for i in peaks:
        if merged and x[i] - x[merged[-1]] < 0.08:
            if top[i] > top[merged[-1]]:
                merged[-1] = i
        else:
            merged.append(i)
    if len(merged) < 2:
        return None, None
    two = sorted(sorted(merged, key=lambda i: -top[i])[:2], key=lambda i: x[i])
    return float(x[two[1]]), float(x[two[0]])


# -- the statements, as a table ------------------------------------------------------------------
class Context:
    """The run folders of one report, with each case's metrics and meta read once."""

    def __init__(self, folders: dict[str, Path], sweeps: dict[str, Path]) -> None:
        self.folders, self.sweeps = folders, sweeps
        self._metrics: dict[str, pl.DataFrame] = {}

    def metrics(self, case: str) -> pl.DataFrame:
        if case not in self._metrics:
            self._metrics[case] = impact_metrics(self.folders[case])
        return self._metrics[case]

    def analysis(self, case: str) -> dict[str, Any]:
        return dict(io.read_meta(self.folders[case])["analysis"])

    def at(self, case: str, t: float, column: str) -> float | None:
        return _at(self.metrics(case), t, column)


@dataclass(frozen=True)
class Near:
    """Agreed when ``|ours − target| ≤ tolerance``."""

    target: float
    tolerance: float
    unit: str = ""


@dataclass(frozen=True)
class AtLeast:
    """Agreed when ``ours ≥ threshold``; ``ours`` is shown as ``label = value``."""

    threshold: float
    label: str
    show_difference: bool = True


@dataclass(frozen=True)
class Claim:
    """One row of :data:`CLAIMS`: what the paper says and how we measure and judge it.

    ``measure(ctx)`` returns the value for a :class:`Near` or :class:`AtLeast` judge (None:
    not measured), or a whole :class:`Statement` when ``judge`` is None (checks whose reading
    needs more than one number).
    """

    figure: str
    case: str
    paper: str
    measured_as: str
    measure: Callable[[Context], Any]
    judge: Near | AtLeast | None = None

    def statement(self, ctx: Context) -> Statement:
        value = self.measure(ctx)
        if self.judge is None:
            return value  # type: ignore[no-any-return]
        if isinstance(self.judge, Near):
            j = self.judge
            return _near(
                self.figure,
                self.case,
                self.paper,
                self.measured_as,
                value,
                j.target,
                j.tolerance,
                j.unit,
            )
        j = self.judge
        diff = (
            ""
            if value is None or not j.show_difference
            else f"{value - j.threshold:+.2f} vs {j.threshold:g}"
        )
        return _check(
            self.figure,
            self.case,
            self.paper,
            self.measured_as,
            f"{j.label} = {_fmt(value)}",
            None if value is None else value >= j.threshold,
            diff,
        )


def _crown_at_052(ctx: Context) -> Statement:
    a = ctx.analysis("single")
    crown = ctx.at("single", 0.52, "H_d_plus")
    phase = ctx.at("single", 0.52, "crown_phase")
    return _check(
        "Fig. 1",
        "single",
        "crater, then a crown-shaped rim by t = 0.52 s",
        "crown phase on at t = 0.52 s with rim height H_d⁺ ≥ 3 dx/d",
        f"H_d⁺ = {_fmt(crown)}, crown phase {'on' if phase else 'off'}",
        None if crown is None else bool(phase) and crown >= 3 * a["dx"] / a["d"],
        "",
    )


def _crater_width(ctx: Context) -> Statement:
    m = ctx.metrics("single")
    deepest_h = m["H_c"].max() if m.height else None
    if deepest_h is None or deepest_h <= 0:  # type: ignore[operator]
        return _check("Fig. 1", "single", "crater width ≈ 2.5 d", "D_c⁺", "–", None, "")
    deepest = m.filter(pl.col("H_c") == pl.col("H_c").max()).sort("t").row(0, named=True)
    width = deepest["D_c_plus"]
    return _near(
        "Fig. 1",
        "single",
        "crater width at maximum depth ≈ 2.5 d",
        f"D_c⁺ at the time of maximum H_c (t = {deepest['t']:.2f} s)",
        None if width is None else float(width),
        2.5,
        0.25,
    )


def _column_top(case: str) -> Callable[[Context], float | None]:
    def measure(ctx: Context) -> float | None:
        top = ctx.at(case, 0.88, "H_s_all")
        return None if top is None else ctx.analysis(case)["surface_level"] + top

    return measure


def _gauge(ctx: Context) -> Statement:
    probes = pl.read_parquet(ctx.folders["single-gauge"] / "probes.parquet")
    u = np.abs(np.nan_to_num(probes["u"].to_numpy()))
    v = np.abs(np.nan_to_num(probes["v"].to_numpy()))
    if v.size == 0 or v.max() == 0:
        return _check("Fig. 2", "single-gauge", "u_x ≈ 0 at the gauge", "", "–", None, "")
    ratio = float(u.max() / v.max())
    return _check(
        "Fig. 2",
        "single-gauge",
        "u_x ≈ 0 at the gauge (1.0, 0.5) by symmetry",
        "max |u_x| / max |u_y| over the run < 1e-3",
        f"{ratio:.1e} (max |u_y| = {v.max():.3f} m/s)",
        ratio < 1e-3,
        "",
    )


def _crest(which: int) -> Callable[[Context], float | None]:
    """x of the inner (0) or outer (1) of the two highest crests left of the axis, t = 0.54 s."""

    def measure(ctx: Context) -> float | None:
        frame = _frame_at(ctx.folders["vertical"], 0.54)
        if frame is None:
            return None
        a = ctx.analysis("vertical")
        return _crests(frame, a["dx"], a["surface_level"])[which]

    return measure


def _secondary_crown(ctx: Context) -> Statement:
    # The single-frame height: the first drop's crown phase has ended when the second crown
    # rises (rsph.metrics.crown_phase), so the phase-masked H_d is null here.
    a = ctx.analysis("vertical")
    crown = ctx.at("vertical", 0.34, "H_d_frame_plus")
    return _check(
        "Fig. 3",
        "vertical",
        "secondary crown at t = 0.34 s",
        "a rim off the axis at t = 0.34 s: single-frame H_d⁺ ≥ 3 dx/d (its shape: see the figure)",
        f"H_d⁺ = {_fmt(crown)}",
        None if crown is None else crown >= 3 * a["dx"] / a["d"],
        "",
    )


def _splash_each(ctx: Context) -> Statement:
    a = ctx.analysis("horizontal")
    splash = ctx.at("horizontal", 0.30, "H_d_frame_plus")
    return _check(
        "Fig. 4",
        "horizontal",
        "each drop splashes at t = 0.30 s",
        "off-axis rim at t = 0.30 s: H_d⁺ ≥ 3 dx/d",
        f"H_d⁺ = {_fmt(splash)}",
        None if splash is None else splash >= 3 * a["dx"] / a["d"],
        "",
    )


def _deepest_left_cavity(ctx: Context) -> float | None:
    """Time of maximum cavity depth under the left drop (its own axis, x = 0.75 m)."""
    folder = ctx.folders["horizontal"]
    depth = impact_metrics(folder, axes=[0.75], d=ctx.analysis("horizontal")["d"])
    measured = depth.filter(pl.col("H_c").is_not_null() & (pl.col("H_c") > 0)).sort("t")
    if measured.height == 0:
        return None
    return float(measured.filter(pl.col("H_c") == pl.col("H_c").max())["t"][0])


def _side_drops_touch(ctx: Context) -> float | None:
    folder = ctx.folders["rhombus"]
    a = ctx.analysis("rhombus")
    index = io.read_index(folder)
    first = io.read_snapshot(folder / "snapshots" / index[0]["file"])
    side = first.filter((pl.col("y") > a["surface_level"]) & ((pl.col("x") - 1.0).abs() > 0.15))[
        "id"
    ]
    for entry in index:
        frame = io.read_snapshot(folder / "snapshots" / entry["file"])
        low = frame.filter(pl.col("id").is_in(side.implode()))["y"].min()
        if low is not None and float(low) - a["dx"] / 2 <= a["surface_level"] + 1e-9:  # type: ignore[operator]
            return float(entry["t"])
    return None


#: Every quantitative statement of the paper about a named case (docs/method.md §4), in the
#: report's order; the sweep statements follow from :func:`_sweeps`.
CLAIMS: list[Claim] = [
    Claim("Fig. 1", "single", "crater, then a crown-shaped rim by t = 0.52 s", "", _crown_at_052),
    Claim(
        "Fig. 1",
        "single",
        "Worthington jet at t = 0.84 s",
        "central jet above the pool at t = 0.84 s: H_s⁺ ≥ 0.5",
        lambda ctx: ctx.at("single", 0.84, "H_s_plus"),
        AtLeast(0.5, "H_s⁺"),
    ),
    Claim("Fig. 1", "single", "crater width at maximum depth ≈ 2.5 d", "", _crater_width),
    Claim(
        "Fig. 3",
        "single",
        "central column ≈ 1.25 m high at t = 0.88 s (single drop)",
        "top of all liquid on the axis, H + H_s_all, at t = 0.88 s [m]",
        _column_top("single"),
        Near(1.25, 0.1, " m"),
    ),
    Claim("Fig. 2", "single-gauge", "u_x ≈ 0 at the gauge", "", _gauge),
    Claim(
        "Fig. 3",
        "vertical",
        "t = 0.54 s: second-drop edge (splash) near x = 0.75 m",
        "x of the inner of the two highest surface crests left of the axis at t = 0.54 s [m]",
        _crest(0),
        Near(0.75, 0.1, " m"),
    ),
    Claim(
        "Fig. 3",
        "vertical",
        "t = 0.54 s: first-drop edge near x = 0.375 m (no splash)",
        "x of the outer of the two highest surface crests left of the axis at t = 0.54 s [m]",
        _crest(1),
        Near(0.375, 0.1, " m"),
    ),
    Claim(
        "Fig. 3",
        "vertical",
        "central column ≈ 1.5 m high at t = 0.88 s",
        "top of all liquid on the axis, H + H_s_all, at t = 0.88 s [m]",
        _column_top("vertical"),
        Near(1.5, 0.1, " m"),
    ),
    Claim("Fig. 3", "vertical", "secondary crown at t = 0.34 s", "", _secondary_crown),
    Claim("Fig. 4", "horizontal", "each drop splashes at t = 0.30 s", "", _splash_each),
    Claim(
        "Fig. 4",
        "horizontal",
        "cavities largest at t = 0.60 s",
        "time of maximum cavity depth under the left drop (x = 0.75 m) [s]",
        _deepest_left_cavity,
        Near(0.60, 0.05, " s"),
    ),
    Claim(
        "Fig. 4",
        "horizontal",
        "inner splashes merge into one central jet (t = 0.60 s)",
        "liquid on the mid-line x = 1 above the pool at t = 0.60 s: H_s⁺ ≥ 0.25",
        lambda ctx: ctx.at("horizontal", 0.60, "H_s_plus"),
        AtLeast(0.25, "H_s⁺", show_difference=False),
    ),
    Claim(
        "Fig. 8",
        "rhombus",
        "at t = 0.22 s the side drops start to hit",
        "first snapshot where a side-drop particle's bottom reaches H [s]",
        _side_drops_touch,
        Near(0.22, 0.03, " s"),
    ),
]


def _monotone(values: Sequence[float], sign: int) -> bool:
    return all(sign * (b - a) > 0 for a, b in itertools.pairwise(values))


def _sweeps(sweeps: dict[str, Path]) -> list[Statement]:
    rows = []
    v = pl.read_parquet(sweeps["vertical"] / "summary.parquet").sort("value")
    s = v["value"].to_list()
    hc = v["H_c_plus_max"].to_list()
    dc = v["D_c_crater_plus_max"].to_list()
    listing = lambda xs: ", ".join(_fmt(x) for x in xs)  # noqa: E731
    if len(s) > 1:
        rows.append(
            _check(
                "Fig. 6",
                "vertical sweep",
                "H_c⁺ grows with s_h⁺",
                "max H_c⁺ per s_h⁺",
                listing(hc),
                _monotone(hc, +1),
                "",
            )
        )
        rows.append(
            _check(
                "Fig. 6",
                "vertical sweep",
                "D_c⁺ shrinks with s_h⁺",
                "max D_c⁺ over the crater phase per s_h⁺",
                listing(dc),
                _monotone(dc, -1),
                "",
            )
        )
    rows.append(
        _check(
            "Fig. 6",
            "vertical sweep",
            "max H_c⁺ ≈ 0.9–1.1",
            "range of max H_c⁺ over s_h⁺",
            f"{min(hc):.2f}–{max(hc):.2f}",
            min(hc) >= 0.85 and max(hc) <= 1.15,
            f"{min(hc) - 0.9:+.2f} / {max(hc) - 1.1:+.2f}",
        )
    )
    rows.append(
        _check(
            "Fig. 6",
            "vertical sweep",
            "max D_c⁺ ≈ 2.3–2.6",
            "range of max D_c⁺ (crater phase) over s_h⁺",
            f"{min(dc):.2f}–{max(dc):.2f}",
            min(dc) >= 2.2 and max(dc) <= 2.7,
            f"{min(dc) - 2.3:+.2f} / {max(dc) - 2.6:+.2f}",
        )
    )
    if len(s) > 1:
        spread = lambda xs: (max(xs) - min(xs)) / max(np.mean(xs), 1e-12)  # noqa: E731
        rows.append(
            _check(
                "Fig. 6",
                "vertical sweep",
                "s_h⁺ affects H_c⁺ less than D_c⁺",
                "relative spread (max − min)/mean over s_h⁺, H_c⁺ vs D_c⁺",
                f"{spread(hc):.2f} vs {spread(dc):.2f}",
                spread(hc) < spread(dc),
                "",
            )
        )
    h = pl.read_parquet(sweeps["horizontal"] / "summary.parquet").sort("value")
    sl = h["value"].to_list()
    hs, fall = h["H_s_plus_max"].to_list(), h["H_s_plus_largest_fall"].to_list()
    sudden = [
        (f or 0.0) >= 0.25 * (m or 0.0) and (m or 0.0) > 0 for f, m in zip(fall, hs, strict=True)
    ]
    expected = [x <= 1.9 + 1e-9 for x in sl]
    rows.append(
        _check(
            "Fig. 7",
            "horizontal sweep",
            "H_s⁺ drops suddenly for s_l⁺ ≤ 1.9 (jet break-up), not for 2.2 and 2.5",
            "sudden drop: largest fall of H_s⁺ between snapshots ≥ 25 % of its maximum",
            ", ".join(
                f"{x:g}: {'drop' if d else 'no drop'} ({_fmt(f)})"
                for x, d, f in zip(sl, sudden, fall, strict=True)
            ),
            sudden == expected,
            "",
        )
    )
    hd, thd = h["H_d_plus_max"].to_list(), h["t_H_d_plus_max"].to_list()
    if len(sl) > 1:
        rows.append(
            _check(
                "Fig. 7",
                "horizontal sweep",
                "H_d⁺ falls as s_l⁺ grows",
                "max H_d⁺ per s_l⁺",
                listing(hd),
                _monotone([x or 0.0 for x in hd], -1),
                "",
            )
        )
        times = [x for x in thd if x is not None]
        ok = bool(times) and (max(times) - min(times)) <= 0.1 * float(np.mean(times))
        rows.append(
            _check(
                "Fig. 7",
                "horizontal sweep",
                "H_d⁺ peaks at about the same time for all",
                "times of max H_d⁺ within 10 % of their mean [s]",
                listing(thd),
                ok,
                f"spread {max(times) - min(times):.2f} s" if times else "",
            )
        )
    return rows


def evaluate(folders: dict[str, Path], sweeps: dict[str, Path]) -> list[Statement]:
    """Every statement of docs/method.md §4, measured on the run folders: the rows of
    :data:`CLAIMS`, then the sweep statements (when the sweeps ran)."""
    ctx = Context(folders, sweeps)
    rows = [claim.statement(ctx) for claim in CLAIMS]
    if sweeps:
        rows.extend(_sweeps(sweeps))
    return rows


# -- report -------------------------------------------------------------------------------------
FIGURES = [
    ("Fig. 1", "single", "crater and crown (t = 0.52 s), Worthington jet (t = 0.84 s)"),
    ("Fig. 2", "single-gauge", "u_x, u_y and p at the gauge (1.0, 0.5)"),
    ("Fig. 3", "vertical", "two drops on the axis: t = 0.34, 0.54, 0.88 s"),
    ("Fig. 4", "horizontal", "two drops side by side: t = 0.30, 0.60, 0.98 s"),
    ("Fig. 8", "rhombus", "four drops: t = 0.22, 0.28, 0.38 s"),
]
QUALITATIVE = {
    "horizontal": "cavity edges reach the walls and come back by t = 0.98 s",
    "rhombus": "t = 0.28 s one-sided splash; t = 0.38 s nested two-layer splash",
    "single": "crown-shaped rim (its shape)",
}


def _figure_files(folder: Path) -> list[Path]:
    meta = io.read_meta(folder)
    case = meta.get("case", "")
    files = [folder / "figures" / f"{case}_t{t:.2f}.png" for t in meta.get("figure_times", [])]
    files = [f for f in files if f.exists()]
    if not files:  # the run ended before the paper's times: show where it got to
        files.append(folder / "figures" / f"{case}_final.png")
    files.append(folder / "figures" / "gauge.png")
    return [f for f in files if f.exists()]


def report_title(info: dict[str, Any]) -> str:
    """The report's title: the paper, dx, and the ``--set`` settings if any."""
    title = f"rsph reproduce — Zheng, Zhou & Zhang (2024) at dx = {info['dx']:g} m"
    settings = info.get("settings") or {}
    if settings:
        title += ", " + ", ".join(f"{k} = {v}" for k, v in settings.items())
    return title


def report_blocks(
    out: Path,
    folders: dict[str, Path],
    sweeps: dict[str, Path],
    rows: Sequence[Statement],
    info: dict[str, Any],
) -> list[Block]:
    """The report as one list of blocks, rendered to Markdown and HTML by :mod:`rsph._report`
    (the one source of both)."""
    run_wall = sum(float(io.read_meta(f).get("wall_time_s") or 0.0) for f in folders.values())
    sweep_wall = sum(
        float(io.read_meta(case).get("wall_time_s") or 0.0)
        for folder in sweeps.values()
        for case in sorted(folder.iterdir())
        if (case / "meta.json").exists()
    )
    command = info.get("command") or f"rsph.reproduce.reproduce(dx={info['dx']:g})"
    agreed = sum(r.verdict == "agreed" for r in rows)
    disagreed = sum(r.verdict == "disagreed" for r in rows)
    timing = (
        f"Command: `{command}`. Wall time of this call: {info['wall_time_s']:.0f} s. Solver "
        f"wall time recorded in the run folders (all sessions): named cases {run_wall:.0f} s, "
        f"sweep cases {sweep_wall:.0f} s."
    )
    if info.get("solver_time_s") is not None:
        timing += (
            f" Cores: {info.get('cores')}, {float(info.get('cores_busy') or 0.0):.0%} of "
            "their time in the solver."
        )
    blocks: list[Block] = [
        Heading(1, report_title(info)),
        Text(timing),
    ]
    if info.get("settings"):
        blocks.append(
            Alert(
                "Every case ran with "
                + ", ".join(f"`{k} = {v!r}`" for k, v in info["settings"].items())
                + " instead of its own value (`--set`); the verdicts judge that set-up."
            )
        )
    if info.get("t_end") is not None:
        blocks.append(
            Alert(f"Every run stopped at t = {info['t_end']:g} s (a test configuration).")
        )
    blocks.append(
        Text(
            f"Statements: {agreed} agreed, {disagreed} disagreed, "
            f"{len(rows) - agreed - disagreed} not measured."
        )
    )
    if not sweeps:
        blocks.append(
            Alert(
                "The sweeps were not run (`--no-sweeps`): the statements of Figs. 6 and 7 are "
                "left out of the table below."
            )
        )
    blocks += [
        Heading(2, "Statements of the paper (docs/method.md §4)"),
        Table(
            ["figure", "case", "paper", "measured as", "ours", "verdict", "difference"],
            [
                [r.figure, r.case, r.paper, r.measured_as, r.ours, r.verdict, r.difference]
                for r in rows
            ],
            classes=[r.verdict.replace(" ", "-") for r in rows],
            strong_column=5,
        ),
        Text(
            "Qualitative statements, judged by eye on the figures below: "
            + "; ".join(f"{k}: {v}" for k, v in QUALITATIVE.items())
            + "."
        ),
        Heading(2, "Figures"),
    ]
    for fig, case, what in FIGURES:
        blocks.append(Heading(3, f"{fig} — {case}: {what}"))
        blocks += [Figure(f"{fig} {f.stem}", f) for f in _figure_files(folders[case])]
    for fig, family, name in (
        ("Fig. 6", "vertical", "fig6_vertical.png"),
        ("Fig. 7", "horizontal", "fig7_horizontal.png"),
    ):
        if family not in sweeps:
            continue
        blocks.append(Heading(3, f"{fig} — {family} sweep"))
        f = (sweeps[family] / name).resolve()
        if f.exists():
            blocks.append(Figure(fig, f))
    return blocks


def write_report(
    out: Path,
    folders: dict[str, Path],
    sweeps: dict[str, Path],
    rows: Sequence[Statement],
    info: dict[str, Any],
) -> Path:
    """``out/report.md`` (figures linked), ``out/report.html`` (figures inline) — both
    rendered from :func:`report_blocks` — and ``out/statements.json``."""
    blocks = report_blocks(out, folders, sweeps, rows, info)
    md = to_markdown(blocks, out)
    page = to_html(blocks, report_title(info))
    report = out / "report.md"
    io.atomic_write(report, lambda tmp: Path(tmp).write_text(md, encoding="utf-8"))
    io.atomic_write(out / "report.html", lambda tmp: Path(tmp).write_text(page, encoding="utf-8"))
    io.write_json(out / "statements.json", [r.__dict__ for r in rows])
    return report
