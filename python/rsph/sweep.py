"""Parameter sweeps of the paper's drop-pair cases (Figs. 6 and 7), locally or on a Dask cluster.

One case per value of the spacing: ``vertical`` varies ``s_h⁺`` (the upper drop ``s_h⁺ d``
above the lower, :func:`rsph.scenarios.vertical_pair`), ``horizontal`` varies ``s_l⁺`` (centres
``s_l⁺ d`` apart, :func:`rsph.scenarios.horizontal_pair`). Each case is one task: it runs
single-threaded into its own run folder ``OUT/s_h_1.30`` (or ``s_l_…``), measures it with
:func:`rsph.metrics.impact_metrics`, writes ``metrics.parquet`` into that folder — the mark of
a finished case, so a sweep started again skips it — and returns the metrics. Cases run in
local processes (:class:`concurrent.futures.ProcessPoolExecutor`) or, given a scheduler
address, as tasks of a ``dask.distributed`` cluster (the ``[cluster]`` extra), whose workers
must see ``OUT`` (a shared file system).

Outputs in ``OUT``: ``metrics.parquet`` (every case's metrics against time, with columns
``family`` and ``value``), ``summary.parquet`` (per case the maximum of each metric and the
first time it is reached) and the figure of the family (``fig6_vertical.png``: H_c⁺ and D_c⁺
against t; ``fig7_horizontal.png``: H_s⁺ and H_d⁺ against t).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from . import io
from ._jobs import Job, estimate_cost, run_jobs, run_jobs_dask
from .metrics import impact_metrics

__all__ = ["FAMILIES", "SUMMARY_METRICS", "cli_sweep", "plot_sweep", "summarize", "sweep"]

#: family -> (scenario builder name, spacing symbol, default h⁺)
FAMILIES: dict[str, tuple[str, str, float]] = {
    "vertical": ("vertical_pair", "s_h", 1.0),
    "horizontal": ("horizontal_pair", "s_l", 1.9),
}

#: Metrics whose maximum and time of maximum go into ``summary.parquet``.
SUMMARY_METRICS = (
    "H_c_plus",
    "D_c_plus",
    "D_c_crater_plus",
    "H_s_plus",
    "H_s_all_plus",
    "H_d_plus",
    "n_fragments",
)

#: The paper figure of each family: metrics drawn, file name.
FIGURES: dict[str, tuple[tuple[str, str], str]] = {
    "vertical": (("H_c_plus", "D_c_plus"), "fig6_vertical.png"),
    "horizontal": (("H_s_plus", "H_d_plus"), "fig7_horizontal.png"),
}


#: Parameters ``settings`` may not change, and why: the lattice spacing and end time have
#: their own arguments, and the sweeps and the paper's statements are of the 2D cases.
OWN_PARAMETERS = {
    "dx": "it is the argument dx (--dx)",
    "t_end": "it is the argument t_end (--t-end)",
    "dim": "the sweeps and the paper's statements are of the 2D cases",
}


@dataclass(frozen=True)
class Case:
    """One sweep case: what to run and where. ``settings`` are parameter overrides applied to
    the case's scenario (:meth:`rsph.Scenario.replace`), as (name, value) pairs."""

    family: str
    value: float
    h_plus: float
    dx: float
    t_end: float | None
    run_dir: str
    settings: tuple[tuple[str, Any], ...] = ()


def check_settings(settings: Mapping[str, Any] | None) -> tuple[tuple[str, Any], ...]:
    """``settings`` as sorted (name, value) pairs; a name the sweep sets itself is refused."""
    pairs = tuple(sorted((settings or {}).items()))
    for name, _ in pairs:
        if name in OWN_PARAMETERS:
            raise ValueError(
                f"settings: {name!r} cannot be set for every case: {OWN_PARAMETERS[name]}"
            )
    return pairs


def case_dir_name(family: str, value: float) -> str:
    return f"{FAMILIES[family][1]}_{value:.2f}"


def case_scenario(case: Case) -> Any:
    """The scenario of a sweep case."""
    from rsph import scenarios

    builder = getattr(scenarios, FAMILIES[case.family][0])
    sc = builder(case.value, h_plus=case.h_plus, dx=case.dx)
    return sc.replace(**dict(case.settings)) if case.settings else sc


def run_case(case: Case, threads: int = 1) -> pl.DataFrame:
    """Run one case on ``threads`` threads (unless finished already) and return its metrics.

    A folder with ``metrics.parquet`` whose run finished (or diverged) at the case's end
    time is a finished case and is only read. A folder without it
    is left over from a stopped sweep and is resumed from its last snapshot (``rsph.run``'s
    ``resume=True``, which retraces the uninterrupted run exactly). A case whose solver
    diverges is measured up to its last snapshot; its rows say ``status = "diverged"``.
    """
    # late: a Dask worker unpickles this module's functions before it needs the solver
    from rsph._core import SimulationDiverged
    from rsph.run import finished, run

    run_dir = Path(case.run_dir)
    done = run_dir / "metrics.parquet"
    scenario = case_scenario(case)
    end = scenario.t_end if case.t_end is None else case.t_end
    if done.exists() and finished(run_dir, end, or_diverged=True):
        return pl.read_parquet(done)
    status = "finished"
    try:
        run(
            scenario,
            run_dir,
            t_end=case.t_end,
            threads=threads,
            resume=True,
            progress=False,
            figures=False,
        )
    except SimulationDiverged:
        status = "diverged"
    metrics = impact_metrics(run_dir).select(
        pl.lit(case.family).alias("family"),
        pl.lit(case.value).alias("value"),
        pl.lit(case.dx).alias("dx"),
        pl.lit(status).alias("status"),
        pl.all(),
    )
    io.write_parquet(done, metrics)
    return metrics


def summarize(metrics: pl.DataFrame) -> pl.DataFrame:
    """Per case (``family``, ``value``): maximum of each metric and the first time it occurs.

    Columns ``<metric>_max`` and ``t_<metric>_max`` for every name in :data:`SUMMARY_METRICS`
    (nulls are ignored; ``D_c_crater_plus`` is ``D_c⁺`` over the crater phase, up to the time
    of maximum ``H_c``, docs/method.md §5), and ``H_s_plus_largest_fall`` with its time: the largest
    decrease of ``H_s⁺`` from one snapshot to the next (a jet tip breaking off, Fig. 7).
    """
    aggs: list[pl.Expr] = []
    for name in SUMMARY_METRICS:
        col = pl.col(name)
        aggs.append(col.max().alias(f"{name}_max"))
        aggs.append(pl.col("t").filter(col == col.max()).first().alias(f"t_{name}_max"))
    # Fig. 7's "sudden drop" of H_s⁺: the largest fall between two consecutive snapshots.
    fall = pl.col("H_s_plus").shift(1) - pl.col("H_s_plus")
    aggs.append(fall.max().alias("H_s_plus_largest_fall"))
    aggs.append(pl.col("t").filter(fall == fall.max()).first().alias("t_H_s_plus_largest_fall"))
    return (
        metrics.sort("family", "value", "t")
        .group_by("family", "value", "dx", maintain_order=True)
        .agg(*aggs)
    )


def plot_sweep(metrics: pl.DataFrame, family: str, path: str | Path) -> Path:
    """The paper's figure for ``family``: two panels of a metric against t, one line per value."""
    from matplotlib.figure import Figure

    names, _ = FIGURES[family]
    symbol = FAMILIES[family][1]
    fig = Figure(figsize=(10, 4), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, name in zip(axes, names, strict=True):
        for (value,), case in metrics.sort("value", "t").group_by("value", maintain_order=True):
            ax.plot(case["t"], case[name], label=f"${symbol}^+ = {value:g}$")
        pretty = name.removesuffix("_plus")
        ax.set(xlabel="t [s]", ylabel=f"${pretty}^+$", title=f"${pretty}^+$ against time")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    dx = metrics["dx"][0] if metrics.height else float("nan")
    fig.suptitle(f"{family} sweep, dx = {dx:g} m")
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path


def case_jobs(cases: Sequence[Case]) -> list[Job]:
    """The cases as :class:`rsph._jobs.Job` (label, estimated cost, folder, runner).

    Every case's scenario is validated, and every folder that would be reused checked
    against it (:func:`rsph.run.check_reusable`), before any case starts.
    """
    from rsph.run import check_reusable

    jobs = []
    for case in cases:
        sc = case_scenario(case)
        sc.validate()
        check_reusable(case.run_dir, sc)
        label = f"{case.family} {FAMILIES[case.family][1]}+ = {case.value:g}"
        jobs.append(Job(label, estimate_cost(sc, case.t_end), case.run_dir, run_case, (case,)))
    return jobs


def _local(cases: Sequence[Case], cores: int) -> Iterable[pl.DataFrame]:
    report = run_jobs(case_jobs(cases), cores)
    return report.results


def dask_client(scheduler: str) -> Any:
    """A ``dask.distributed.Client`` for ``scheduler``, with a clear error if dask is absent."""
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RuntimeError(
            "a scheduler address needs dask.distributed: pip install 'rsph[cluster]'"
        ) from exc
    return Client(scheduler)


def _dask(cases: Sequence[Case], scheduler: str) -> Iterable[pl.DataFrame]:
    with dask_client(scheduler) as client:
        return run_jobs_dask(case_jobs(cases), client).results


def sweep(
    family: str,
    values: Iterable[float],
    *,
    h_plus: float | None = None,
    dx: float = 0.01,
    t_end: float | None = None,
    out: str | Path,
    cores: int = 2,
    scheduler: str | None = None,
    workers: int | None = None,
    settings: Mapping[str, Any] | None = None,
) -> pl.DataFrame:
    """Run one case per value and return the summary (also written to ``out``).

    Args:
        family: ``"vertical"`` (values are ``s_h⁺``) or ``"horizontal"`` (values are ``s_l⁺``).
        values: the spacings, in drop diameters.
        h_plus: release height of the lower drops' centres above the pool, in d (default 1.0
            for vertical, 1.9 for horizontal, as in the paper).
        dx: lattice spacing [m].
        t_end: end time [s]; None uses the scenario's.
        out: sweep folder; each case's run folder goes under it.
        cores: CPU cores to keep busy: cases run in parallel local processes, longest
            first, with threads per case chosen by size (:mod:`rsph._jobs`); progress lines
            (case k of N, each case's progress, total ETA) on stderr. Ignored with
            ``scheduler``.
        scheduler: address of a ``dask.distributed`` scheduler (e.g. ``tcp://host:8786``);
            there each case runs single-threaded.
        workers: deprecated name of ``cores``.
        settings: scenario or solver parameters of every case (e.g. ``{"shifting":
            "sun2017"}``), applied with :meth:`rsph.Scenario.replace`; ``dx`` and ``t_end``
            are the arguments above. Recorded in each case's ``meta.json``.

    Returns:
        The summary frame (see :func:`summarize`), one row per value in ascending order.

    Raises:
        ConfigError: an unknown or invalid parameter, or an ``out`` holding cases of another
            set-up (another ``dx`` or ``settings``) — before any case starts.
    """
    if family not in FAMILIES:
        raise ValueError(f"family: got {family!r}; expected one of {sorted(FAMILIES)}")
    values = sorted(float(v) for v in values)
    if not values:
        raise ValueError("values: empty; give at least one spacing")
    names = [case_dir_name(family, v) for v in values]
    if len(set(names)) != len(names):
        raise ValueError(f"values: {values} are not distinct to two decimals")
    if workers is not None:
        warnings.warn("sweep(workers=...) is deprecated; use cores=", DeprecationWarning, 2)
        cores = workers
    if cores < 1:
        raise ValueError(f"cores: got {cores}; must be >= 1")
    pairs = check_settings(settings)
    out = Path(out)
    cases = sweep_cases(family, values, h_plus=h_plus, dx=dx, t_end=t_end, out=out, settings=pairs)
    case_jobs(cases)  # validates every case before the folder is made
    out.mkdir(parents=True, exist_ok=True)
    results = _dask(cases, scheduler) if scheduler else _local(cases, cores)
    return collect(family, list(results), out)


def sweep_cases(
    family: str,
    values: Sequence[float],
    *,
    h_plus: float | None,
    dx: float,
    t_end: float | None,
    out: Path,
    settings: tuple[tuple[str, Any], ...] = (),
) -> list[Case]:
    """The cases of a sweep (folders under ``out``), values ascending; ``settings`` as
    :func:`check_settings` returns them."""
    h = FAMILIES[family][2] if h_plus is None else float(h_plus)
    return [
        Case(
            family,
            v,
            h,
            float(dx),
            t_end,
            str((out / case_dir_name(family, v)).resolve()),
            settings,
        )
        for v in sorted(values)
    ]


def collect(family: str, results: Sequence[pl.DataFrame], out: Path) -> pl.DataFrame:
    """The sweep's outputs from its cases' metrics: metrics, summary and figure in ``out``."""
    metrics = pl.concat(list(results), how="diagonal_relaxed").sort("value", "t")
    summary = summarize(metrics)
    io.write_parquet(out / "metrics.parquet", metrics)
    io.write_parquet(out / "summary.parquet", summary)
    plot_sweep(metrics, family, out / FIGURES[family][1])
    return summary


def cli_sweep(args: argparse.Namespace) -> int:
    """``rsph sweep``: parse the arguments, run :func:`sweep`, print the summary."""
    try:
        values = [float(v) for v in str(args.values).split(",") if v.strip()]
    except ValueError:
        print(
            f"rsph sweep: --values {args.values!r}: expected numbers like 1.3,1.6", file=sys.stderr
        )
        return 2
    from .cli import cores_option, parse_sets

    start = time.perf_counter()
    try:
        summary = sweep(
            args.family,
            values,
            h_plus=args.h_plus,
            dx=0.01 if args.dx is None else args.dx,
            t_end=args.t_end,
            out=args.out,
            cores=cores_option(args, "rsph sweep"),
            scheduler=args.scheduler,
            settings=parse_sets(getattr(args, "set", []), "rsph sweep"),
        )
    except (ValueError, RuntimeError) as exc:
        print(f"rsph sweep: {exc}", file=sys.stderr)
        return 2
    columns = ["value"] + [f"{name}_max" for name in SUMMARY_METRICS if "fragments" not in name]
    with pl.Config(tbl_rows=-1, tbl_cols=-1, float_precision=3):
        print(summary.select(columns))
    print(f"sweep of {len(values)} cases in {time.perf_counter() - start:.1f} s -> {args.out}")
    return 0
