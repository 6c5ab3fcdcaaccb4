"""`rsph reproduce`: run every case and sweep of the paper, then report ours against its claims.

Paper: Zheng, Zhou, Zhang, Chinese J. Comput. Mech. 41(6), 2024 (docs/method.md §4). The five named
cases (``single``, ``single-gauge``, ``vertical``, ``horizontal``, ``rhombus``) run into
``OUT/cases/<name>``, the two sweeps (Figs. 6 and 7, ``s⁺ ∈ {1.3, 1.6, 1.9, 2.2, 2.5}``) into
``OUT/sweep-vertical`` and ``OUT/sweep-horizontal`` through :func:`rsph.sweep`. Every run
folder is reused: a finished case is only read, an unfinished one resumes from its last
snapshot, so a stopped ``reproduce`` started again picks up where it was.

Then ``OUT/report.md`` and ``OUT/report.html`` (the same, figures inline as base64 PNG): per
paper figure our figure at the paper's times, and one table row per quantitative statement of
the paper with our value and whether it agrees (:mod:`rsph._paper_statements` says how each
one is measured and judged).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from . import scenarios
from ._jobs import Job, estimate_cost, run_jobs, run_jobs_dask
from ._paper_statements import evaluate, write_report
from .run import check_reusable, finished, run
from .sweep import case_jobs, check_settings, collect, dask_client, sweep_cases

__all__ = ["PAPER_CASES", "SWEEP_VALUES", "cli_reproduce", "reproduce"]

#: The paper's named cases, in the order of its figures.
PAPER_CASES = ("single", "single-gauge", "vertical", "horizontal", "rhombus")
#: Drop spacings of both sweeps (s_h⁺ for Fig. 6, s_l⁺ for Fig. 7), in drop diameters.
SWEEP_VALUES = (1.3, 1.6, 1.9, 2.2, 2.5)


def paper_case(
    name: str, dx: float, settings: tuple[tuple[str, Any], ...] = ()
) -> scenarios.Scenario:
    """The named paper case at ``dx`` with ``settings`` (name, value pairs) applied."""
    return scenarios.get(name, dx=dx, **dict(settings))


def run_paper_case(
    name: str,
    dx: float,
    t_end: float | None,
    run_dir: str,
    settings: tuple[tuple[str, Any], ...] = (),
    threads: int = 1,
) -> str:
    """Run (or resume, or just reuse) one named paper case; returns its folder.

    A top-level function so that a Dask worker can run it too.
    """
    sc = paper_case(name, dx, settings)
    end = sc.t_end if t_end is None else float(t_end)
    folder = Path(run_dir)
    if not finished(folder, end):
        run(sc, folder, t_end=end, threads=threads, resume=True, progress=False, figures=True)
    return str(folder)


def _jobs(
    dx: float,
    t_end: float | None,
    folders: dict[str, Path],
    sweep_cases: Sequence[Any],
    settings: tuple[tuple[str, Any], ...],
) -> list[Job]:
    """Every case as a job; each scenario validated and each reused folder checked against it
    (:func:`rsph.run.check_reusable`) before any case starts."""
    jobs = []
    for name, folder in folders.items():
        sc = paper_case(name, dx, settings)
        sc.validate()
        check_reusable(folder, sc)
        jobs.append(
            Job(
                name,
                estimate_cost(sc, t_end),
                str(folder),
                run_paper_case,
                (name, dx, t_end, str(folder), settings),
            )
        )
    return jobs + case_jobs(sweep_cases)


def reproduce(
    dx: float = 0.02,
    out: str | Path = "reproduce",
    cores: int = 2,
    scheduler: str | None = None,
    *,
    sweeps: bool = True,
    settings: Mapping[str, Any] | None = None,
    workers: int | None = None,
    _t_end: float | None = None,
    _sweep_values: Sequence[float] = SWEEP_VALUES,
) -> Path:
    """Run every paper case and both sweeps at ``dx``, then write the report.

    Args:
        dx: lattice spacing [m] (0.005 is the paper-grade resolution, docs/method.md §4).
        out: output folder (created; reused on a second call).
        cores: CPU cores to keep busy: all cases (named and sweep) run as one plan, longest
            first, with threads per case chosen by size (:mod:`rsph._jobs`); progress lines
            (case k of N, each case's progress, total ETA) and the total solver time on
            stderr.
        scheduler: a ``dask.distributed`` scheduler address: cases and sweep cases run there
            single-threaded (its workers must see ``out``).
        sweeps: run the two sweeps (ten more runs); without them the report measures the
            named cases' statements only and says which statements it left out.
        settings: scenario or solver parameters of every case, named and sweep (e.g.
            ``{"shifting": "sun2017"}``: the paper judged with particle shifting); ``dx`` is
            the argument above. The report's header and ``statements.json``'s run folders
            record them.
        _t_end: end time of every run instead of the cases' own (tests only).
        _sweep_values: the spacings of both sweeps (tests only).
        workers: deprecated name of ``cores``.

    Returns:
        The path of ``report.md``.

    Raises:
        ConfigError: an unknown or invalid parameter, or an ``out`` holding runs of another
            set-up (another ``dx`` or ``settings``) — before any case starts.
    """
    if not dx > 0:
        raise ValueError(f"dx: got {dx}; must be > 0")
    if workers is not None:
        warnings.warn("reproduce(workers=...) is deprecated; use cores=", DeprecationWarning, 2)
        cores = workers
    if cores < 1:
        raise ValueError(f"cores: got {cores}; must be >= 1")
    pairs = check_settings(settings)
    out = Path(out)
    start = time.perf_counter()
    folders = {name: (out / "cases" / name).resolve() for name in PAPER_CASES}
    families = ("vertical", "horizontal") if sweeps else ()
    sweep_folders = {family: out / f"sweep-{family}" for family in families}
    per_family = {
        family: sweep_cases(
            family, _sweep_values, h_plus=None, dx=dx, t_end=_t_end, out=folder, settings=pairs
        )
        for family, folder in sweep_folders.items()
    }
    cases = [c for family in families for c in per_family[family]]
    jobs = _jobs(dx, _t_end, folders, cases, pairs)
    out.mkdir(parents=True, exist_ok=True)
    for folder in sweep_folders.values():
        folder.mkdir(parents=True, exist_ok=True)
    if scheduler:
        with dask_client(scheduler) as client:
            report = run_jobs_dask(jobs, client)
    else:
        report = run_jobs(jobs, cores)
    results = report.results[len(folders) :]
    for family, folder in sweep_folders.items():
        mine = [r for r, c in zip(results, cases, strict=True) if c.family == family]
        collect(family, mine, folder)
    solver = {
        "solver_time_s": report.solver_s,
        "core_seconds": report.core_s,
        "cores": report.cores,
        "cores_busy": report.busy,
    }
    rows = evaluate(folders, sweep_folders)
    info: dict[str, Any] = {
        "dx": dx,
        "command": " ".join(["rsph", "reproduce", *sys.argv[2:]])
        if Path(sys.argv[0]).name == "rsph"
        else None,
        "wall_time_s": time.perf_counter() - start,
        "t_end": _t_end,
        "settings": dict(pairs),
        **solver,
    }
    return write_report(out, folders, sweep_folders, rows, info)


def cli_reproduce(args: argparse.Namespace) -> int:
    """``rsph reproduce``: run :func:`reproduce` with the parsed arguments."""
    from .cli import cores_option, parse_sets

    dx = 0.02 if args.dx is None else float(args.dx)
    out = Path("reproduce") if args.out is None else Path(args.out)
    workers = cores_option(args, "rsph reproduce")
    start = time.perf_counter()
    try:
        report = reproduce(
            dx=dx,
            out=out,
            cores=workers,
            scheduler=args.scheduler,
            sweeps=not getattr(args, "no_sweeps", False),
            settings=parse_sets(getattr(args, "set", []), "rsph reproduce"),
        )
    except (ValueError, RuntimeError) as exc:
        print(f"rsph reproduce: {exc}", file=sys.stderr)
        return 2
    print(f"reproduce at dx = {dx:g} m in {time.perf_counter() - start:.0f} s -> {report}")
    return 0
