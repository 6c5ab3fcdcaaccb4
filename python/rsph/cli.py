"""The ``rsph`` command line.

::

    rsph list
    rsph run CASE [--dx DX] [--t-end T] [--out DIR] [--threads N] [--output-every DT]
                  [--set key=value ...] [--config case.toml] [--resume] [--quiet]
    rsph plot RUN_DIR
    rsph sweep vertical|horizontal --values 1.3,1.6 [--h-plus X] [--dx DX] [--t-end T]
                  --out DIR [--workers N | --scheduler ADDRESS]
    rsph reproduce [--dx DX] [--out DIR] [--no-sweeps] [--workers N | --scheduler ADDRESS]
    rsph bench [--case single] [--dx 0.005] [--h-factor 2.0] [--steps N] [--threads N] [--json]

A ``--config`` file holds scenario fields (see :class:`rsph.scenarios.Scenario`), optionally
the case name, a ``[tank]`` table and ``[[drops]]``; ``--set`` and the flags override it::

    case = "single"
    dx = 0.01
    alpha = 0.05
    damping_beta = 50.0
    [tank]
    depth = 0.8
    [[drops]]
    center = [1.0, 1.4]
    diameter = 0.2

``--set`` values are read as TOML values (``--set damping_walls='["left", "right"]'``), and
as bare text when they are not (``--set wall_slip=no-slip``).

Exit status: 0 done, 1 bad configuration or a diverged run, 2 bad usage, 130 interrupted.
Errors are one line on stderr, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["main"]


class UsageError(Exception):
    """Bad command-line usage (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message}")


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def _parser() -> _Parser:
    p = _Parser(prog="rsph", description="δ-SPH multi-droplet impact simulations.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sub.add_parser("list", help="list the named cases")

    r = sub.add_parser("run", help="run a named case into a folder")
    r.add_argument("case", nargs="?", help="case name (see `rsph list`)")
    r.add_argument("--dx", type=_positive_float, help="lattice spacing [m]")
    r.add_argument("--t-end", type=_positive_float, help="end time [s]")
    r.add_argument("--out", type=Path, help="run folder (default runs/CASE-dxDX)")
    r.add_argument("--threads", type=_positive_int, help="solver threads (default: all)")
    r.add_argument("--output-every", type=_positive_float, help="snapshot interval [s]")
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario parameter (repeatable), e.g. --set alpha=0.05",
    )
    r.add_argument("--config", type=Path, help="TOML file of scenario parameters")
    r.add_argument("--resume", action="store_true", help="continue the run in --out")
    r.add_argument("--quiet", action="store_true", help="no progress bar")

    pl = sub.add_parser("plot", help="(re)draw the figures of a run folder")
    pl.add_argument("run_dir", type=Path)

    def scheduling(sp: argparse.ArgumentParser) -> None:
        group = sp.add_mutually_exclusive_group()
        group.add_argument("--workers", type=_positive_int, help="local worker processes")
        group.add_argument("--scheduler", help="address of a distributed scheduler")

    s = sub.add_parser("sweep", help="a parameter sweep of the paper (Figs. 6, 7)")
    s.add_argument("family", choices=["vertical", "horizontal"])
    # Kept as text: rsph.sweep parses it (comma-separated s_h+ or s_l+ values).
    s.add_argument("--values", required=True, help="s_h+ or s_l+ values, e.g. 1.3,1.6")
    s.add_argument("--h-plus", type=_positive_float)
    s.add_argument("--dx", type=_positive_float)
    s.add_argument("--t-end", type=_positive_float)
    s.add_argument("--out", type=Path, required=True)
    scheduling(s)

    rp = sub.add_parser("reproduce", help="run every case and sweep of the paper")
    rp.add_argument("--dx", type=_positive_float, help="lattice spacing [m] (default 0.02)")
    rp.add_argument("--out", type=Path, help="output folder (default reproduce/)")
    rp.add_argument(
        "--no-sweeps",
        action="store_true",
        help="run the five named cases only (the sweeps are 10 more runs); "
        "the sweep statements are then not measured",
    )
    scheduling(rp)

    b = sub.add_parser(
        "bench",
        help="time the solver: particle-steps per second, per-stage times, memory",
        description="Build CASE, take a warm-up of STEPS/5 steps, then time STEPS steps "
        "(a step = predictor + corrector, two force evaluations).",
    )
    b.add_argument("--case", default="single", help="case name (default single)")
    b.add_argument("--dx", type=_positive_float, default=0.005, help="lattice spacing [m]")
    b.add_argument("--h-factor", type=_positive_float, default=2.0, help="h / dx (default 2.0)")
    b.add_argument("--steps", type=_positive_int, help="timed steps (default: 3e7 particle-steps)")
    b.add_argument("--threads", type=_positive_int, help="solver threads (default: all)")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    return p


def _parse_value(text: str) -> Any:
    """A TOML value (number, bool, array, quoted string), else the bare text."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _overrides(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ._core import ConfigError

    values: dict[str, Any] = {}
    case = args.case
    if args.config is not None:
        try:
            with open(args.config, "rb") as fh:
                config = tomllib.load(fh)
        except OSError as exc:
            raise ConfigError(f"cannot read config {args.config}: {exc.strerror}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"config {args.config} is not valid TOML: {exc}") from None
        case = case or config.pop("case", None)
        config.pop("case", None)
        for key, value in config.items():
            if key == "tank" and isinstance(value, dict):
                values.update({f"tank.{k}": v for k, v in value.items()})
            else:
                values[key] = value
    if case is None:
        raise UsageError("rsph run: name a case (see `rsph list`) or give one in --config")
    for item in args.set:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"rsph run: --set expects KEY=VALUE, got {item!r}")
        values[key.strip()] = _parse_value(text.strip())
    if args.dx is not None:
        values["dx"] = args.dx
    if args.t_end is not None:
        values["t_end"] = args.t_end
    if args.output_every is not None:
        values["output_every"] = args.output_every
    return case, values


def _cmd_list(args: argparse.Namespace) -> int:
    from .scenarios import list_cases

    cases = list_cases()
    width = max(map(len, cases))
    for name, text in cases.items():
        print(f"{name:<{width}}  {text}")
    return 0


def _cmd_run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from . import scenarios
    from .run import check_run_dir, resume_hint, run

    case, values = _overrides(args)
    sc = scenarios.get(case, **values)
    sc.validate()
    out = args.out if args.out is not None else Path("runs") / f"{sc.name}-dx{sc.dx:g}"
    command = ["rsph", *argv]
    if args.out is None:
        command += ["--out", str(out)]
    check_run_dir(out, args.resume)
    print(f"rsph: {sc.name}, dx = {sc.dx:g} m, t_end = {sc.t_end:g} s -> {out}", file=sys.stderr)
    try:
        result = run(
            sc,
            out,
            threads=args.threads,
            resume=args.resume,
            progress=not args.quiet,
            command=command,
        )
    except KeyboardInterrupt:
        print(
            f"\nrsph: interrupted; last state saved in {out}/snapshots. "
            f"Resume with: {resume_hint(out)}",
            file=sys.stderr,
        )
        return 130
    figures = sorted((Path(result.path) / "figures").glob("*.png"))
    print(
        f"finished t = {result.time:.4f} s in {result.n_steps} steps, "
        f"{result.wall_time_s:.1f} s wall; run folder {result.path}"
    )
    print(f"figures ({len(figures)}) in {Path(result.path) / 'figures'}:")
    for f in figures:
        print(f"  {f}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from ._core import ConfigError
    from .plotting import plot_run

    if not (args.run_dir / "meta.json").is_file():
        raise ConfigError(f"{args.run_dir} is not a run folder (no meta.json)")
    for f in plot_run(args.run_dir):
        print(f)
    return 0


def _delegate(module: str, function: str, args: argparse.Namespace) -> int:
    try:
        mod = importlib.import_module(f"rsph.{module}")
    except ModuleNotFoundError as exc:
        if exc.name != f"rsph.{module}":
            raise
        print(
            f"rsph: error: `rsph {args.command}` is not available yet "
            f"(module rsph.{module} is missing)",
            file=sys.stderr,
        )
        return 2
    return int(getattr(mod, function)(args))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rsph`` command; returns the exit status."""
    from ._core import ConfigError, SimulationDiverged

    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = _parser().parse_args(argv)
        if args.command == "list":
            return _cmd_list(args)
        if args.command == "run":
            return _cmd_run(args, argv)
        if args.command == "plot":
            return _cmd_plot(args)
        if args.command == "sweep":
            return _delegate("sweep", "cli_sweep", args)
        if args.command == "reproduce":
            return _delegate("reproduce", "cli_reproduce", args)
        return _delegate("bench", "cli_bench", args)
    except UsageError as exc:
        print(f"{exc}", file=sys.stderr)
        return 2
    except SimulationDiverged as exc:
        print(
            f"rsph: simulation diverged at step {exc.step}, t = {exc.time:.5g} s "
            f"(particle {exc.particle}): {exc.reason}",
            file=sys.stderr,
        )
        return 1
    except ConfigError as exc:
        print(f"rsph: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"rsph: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\nrsph: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
