"""The ``rsph`` command line.

::

    rsph --version
    rsph list [--dim 3]
    rsph show [CASE] [--dim 3] [--config case.toml] [--set key=value ...] [--dx DX] [--toml]
    rsph run [CASE] [--dim 3] [--dx DX] [--t-end T] [--out DIR] [--threads N]
                  [--output-every DT] [--set key=value ...] [--config case.toml] [--resume]
                  [--quiet]
    rsph run --from RUN[@T] --out NEW [--set key=value ...] [--t-end T] [--threads N]
    rsph plot RUN_DIR
    rsph taylor-green [--dx DX] [--re RE] [--t-end T] [--background P] [--set key=value ...]
    rsph export-vtk RUN_DIR
    rsph probe RUN_DIR --points X,Y;X,Y | --line X0,Y0,X1,Y1,N [--times T,T] [--out FILE]
                  (3D runs: --points X,Y,Z;... | --line X0,Y0,Z0,X1,Y1,Z1,N)
    rsph sweep vertical|horizontal --values 1.3,1.6 [--h-plus X] [--dx DX] [--t-end T]
                  --out DIR [--cores N | --scheduler ADDRESS]
    rsph reproduce [--dx DX] [--out DIR] [--no-sweeps] [--cores N | --scheduler ADDRESS]
    rsph bench [--case single] [--dim 3] [--dx 0.005] [--h-factor 2.0] [--steps N]
               [--threads N] [--simd avx2,avx2+fma] [--rounds N] [--json]

``--dim 3`` selects a case's 3D analogue under the same name (``rsph list --dim 3`` lists them;
``kleefsman-3d`` is the 3D form of ``kleefsman-2d``); a ``--config`` file says ``dim = 3``.

A ``--config`` file holds scenario fields (see :class:`rsph.scenarios.Scenario`; ``rsph show
CASE --toml`` writes all of them), optionally the named case it changes (without one it is a
custom case), a ``[tank]`` table, ``[[drops]]``, ``[[obstacles]]`` and ``[[fluids]]`` (see
docs/cases.md); ``--set`` and the flags override it::

    case = "single"
    dx = 0.01
    alpha = 0.05
    damping_beta = 50.0
    [tank]
    depth = 0.8
    [[drops]]
    center = [1.0, 1.4]
    diameter = 0.2
    [[obstacles]]
    shape = { kind = "rect", lower = [0.9, 0.0], upper = [1.1, 0.3] }

``--set`` values are read as TOML values (``--set damping_walls='["left", "right"]'``), and
as bare text when they are not (``--set wall_slip=no-slip``).

Exit status: 0 done, 1 bad configuration or a diverged run, 2 bad usage, 130 interrupted.
Errors are one line on stderr, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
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


class _Help(argparse.HelpFormatter):
    """Help that states every option's default: explicit ones from ``default=``, computed
    ones in the option's own help text (which then says "default")."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if (
            "default" not in text
            and action.default not in (None, False, [], argparse.SUPPRESS)
            and action.option_strings
        ):
            text += " (default: %(default)s)"
        return text


def _solver_help() -> str:
    """The scenario's solver parameters with unit and allowed values, from the solver's schema
    (``rsph.parameter_schema()``); ``rsph show CASE`` prints a case's values."""
    from ._core import parameter_schema
    from .scenarios._model import SOLVER_FIELDS

    parts = []
    for p in parameter_schema():
        if p["name"] in SOLVER_FIELDS:
            unit = f" [{p['unit']}]" if p["unit"] else ""
            allowed = f" {p['allowed']}" if p["allowed"] else f" ({p['type']})"
            parts.append(f"{p['name']}{unit}:{allowed}")
    return "; ".join(parts) + " (values of a case: rsph show CASE)"


def _dim_option(r: argparse.ArgumentParser) -> None:
    r.add_argument(
        "--dim",
        type=int,
        choices=[2, 3],
        help="2D, or 3 for the case's 3D analogue (same case names; `rsph list --dim 3`) "
        "(default: 2, or the --config file's dim)",
    )


def _case_options(r: argparse.ArgumentParser) -> None:
    """What selects and changes a case: shared by ``run`` and ``show``."""
    r.add_argument(
        "case",
        nargs="?",
        help="named case (see `rsph list`) or a run folder (the case it ran); default: the "
        "--config file's `case`, else a custom case built from the file alone",
    )
    _dim_option(r)
    r.add_argument("--dx", type=_positive_float, help="lattice spacing [m] (default: the case's)")
    r.add_argument("--t-end", type=_positive_float, help="end time [s] (default: the case's)")
    r.add_argument(
        "--output-every",
        type=_positive_float,
        help="snapshot interval [s] (default: the case's, 0.02 s for the paper cases)",
    )
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario parameter (repeatable), e.g. --set alpha=0.05 or "
        "--set tank.depth=0.8; values are TOML (default: none). Solver parameters: "
        + _solver_help(),
    )
    r.add_argument(
        "--config",
        type=Path,
        help="TOML file of scenario parameters, e.g. from `rsph show CASE --toml` (default: none)",
    )
    r.add_argument(
        "--full-domain",
        action="store_true",
        help="simulate the whole tank: no symmetry planes (the 3D paper cases run as quarter "
        "domains, symmetry_x = symmetry_z = 1, by default; docs/method.md §15)",
    )


def _parser() -> _Parser:
    from ._core import __version__

    p = _Parser(
        prog="rsph", description="δ-SPH multi-droplet impact simulations.", formatter_class=_Help
    )
    p.add_argument("--version", action="version", version=f"rsph {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def command(name: str, text: str, **kw: Any) -> argparse.ArgumentParser:
        return sub.add_parser(
            name, help=text, description=kw.pop("description", text), formatter_class=_Help, **kw
        )

    ls = command("list", "list the named cases with their dx, t_end and particle count")
    _dim_option(ls)

    sh = command(
        "show",
        "print a case (named or from --config): a summary, or with --toml the complete TOML "
        "that `rsph run --config FILE` runs back identically",
    )
    _case_options(sh)
    sh.add_argument("--toml", action="store_true", help="print the case as complete TOML")

    r = command(
        "run",
        "run a case into a run folder (or fork a run with --from)",
        description="Run a case into a run folder. With --from RUN[@T], fork instead: start "
        "from RUN's snapshot at (or the latest before) time T [s] (default: its last) with "
        "the --set / --t-end / --output-every changes, into the new folder --out; meta.json "
        "records the parent.",
    )
    _case_options(r)
    r.add_argument(
        "--from",
        dest="parent",
        metavar="RUN[@T]",
        help="fork the run folder RUN from its snapshot at time T (default: no fork)",
    )
    r.add_argument(
        "--out", type=Path, help="run folder (default: runs/NAME-dxDX; required with --from)"
    )
    r.add_argument("--threads", type=_positive_int, help="solver threads (default: all cores)")
    r.add_argument("--resume", action="store_true", help="continue the interrupted run in --out")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument(
        "--vtk",
        choices=["on", "off"],
        default="on",
        help="write the ParaView files (particles.pvd, vtk/); off halves the folder, "
        "`rsph export-vtk` makes them later",
    )

    pl = command(
        "plot",
        "(re)draw the figures of a run folder, or a movie of it",
        description="Draw particle figures of RUN_DIR into RUN_DIR/figures: coloured by --field "
        "with one colour range for the whole run (unless --vmin/--vmax), a perceptually uniform "
        "colour map, walls, damping zones and gauges. With --movie, an animation of every "
        "snapshot instead (MP4 with ffmpeg, else GIF).",
    )
    pl.add_argument("run_dir", type=Path, help="the run folder")
    pl.add_argument(
        "--field",
        default="p",
        choices=["p", "p_dyn", "speed", "vorticity", "body"],
        help="colour by pressure, dynamic pressure p - rho0 g (H - y), |u|, vorticity or body",
    )
    pl.add_argument(
        "--times",
        metavar="T,T",
        help="snapshot times [s] (default: the case's figure times and the last snapshot)",
    )
    pl.add_argument("--vmin", type=float, help="lower end of the colour range (default: the run's)")
    pl.add_argument("--vmax", type=float, help="upper end of the colour range (default: the run's)")
    pl.add_argument(
        "--cmap", help="Matplotlib colour map (default: cividis, RdBu_r for signed fields)"
    )
    pl.add_argument(
        "--movie",
        nargs="?",
        const="",
        metavar="FILE",
        help="write an animation (FILE .gif or .mp4; default figures/CASE.mp4 or .gif)",
    )
    pl.add_argument("--fps", type=_positive_float, default=10.0, help="movie frames per second")

    ev = command(
        "export-vtk",
        "write the ParaView files (particles.pvd, vtk/) of a run folder from its snapshots",
        description="Write vtk/NNNNNN.vtu (fluid), vtk/walls_NNNNNN.vtu (walls with their "
        "pressure) and particles.pvd for every snapshot of RUN_DIR: for a run made with "
        "--vtk off, or to rewrite them. The Parquet files are only read.",
    )
    ev.add_argument("run_dir", type=Path, help="the run folder")

    pr = command(
        "probe",
        "interpolate u, v, p at new points on a finished run's snapshots",
        description="SPH-interpolate velocity and pressure (Shepard-normalised, NaN where dry; "
        "the live probes' code) at points on every snapshot of RUN_DIR, into a Parquet table "
        "(columns t, probe, x, y, u, v, p, snapshot).",
    )
    pr.add_argument("run_dir", type=Path, help="the run folder")
    where = pr.add_mutually_exclusive_group()
    where.add_argument(
        "--points",
        metavar="X,Y;X,Y",
        help="gauge points [m], e.g. 1.0,0.5;0.8,0.5; X,Y,Z for a 3D run (default: none; "
        "give this or --line)",
    )
    where.add_argument(
        "--line",
        metavar="X0,Y0,X1,Y1,N",
        help="N points evenly from (X0, Y0) to (X1, Y1) [m]; X0,Y0,Z0,X1,Y1,Z1,N for a 3D "
        "run (default: none)",
    )
    pr.add_argument(
        "--times",
        metavar="T,T",
        help="only the snapshots first at or after these times [s] (default: every snapshot)",
    )
    pr.add_argument(
        "--out", type=Path, help="output Parquet file (default RUN_DIR/post/probe.parquet)"
    )

    def scheduling(sp: argparse.ArgumentParser) -> None:
        group = sp.add_mutually_exclusive_group()
        group.add_argument(
            "--cores",
            type=_positive_int,
            help="CPU cores to keep busy: cases run in parallel, longest first, and the "
            "threads of each case are chosen by its size (default: 2)",
        )
        group.add_argument(
            "--workers", type=_positive_int, dest="workers_deprecated", help=argparse.SUPPRESS
        )
        group.add_argument(
            "--scheduler",
            help="address of a dask.distributed scheduler, e.g. tcp://host:8786: the cases run "
            "there, single-threaded (default: run locally)",
        )

    def every_case_set(sp: argparse.ArgumentParser) -> None:
        sp.add_argument(
            "--set",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="a scenario or solver parameter of every case (repeatable), e.g. "
            "--set shifting=sun2017; values are TOML; dx and t_end have their own options "
            "(default: none; `rsph run --help` lists the solver parameters)",
        )

    s = command("sweep", "a parameter sweep of the paper (Figs. 6, 7)")
    s.add_argument(
        "family",
        choices=["vertical", "horizontal"],
        help="vertical: s_h+ sweep of Fig. 6; horizontal: s_l+ sweep of Fig. 7",
    )
    # Kept as text: rsph.sweep parses it (comma-separated s_h+ or s_l+ values).
    s.add_argument(
        "--values", required=True, help="comma-separated s_h+ or s_l+ values, e.g. 1.3,1.6"
    )
    s.add_argument(
        "--h-plus",
        type=_positive_float,
        help="release height of the lower drops' centres above the pool, in d "
        "(default: 1.0 vertical, 1.9 horizontal, as the paper)",
    )
    s.add_argument("--dx", type=_positive_float, help="lattice spacing [m] (default: 0.01)")
    s.add_argument(
        "--t-end", type=_positive_float, help="end time [s] (default: the family's, 0.8 / 1.0)"
    )
    s.add_argument("--out", type=Path, required=True, help="sweep folder (required)")
    every_case_set(s)
    scheduling(s)

    rp = command("reproduce", "run every case and sweep of the paper, then report")
    rp.add_argument("--dx", type=_positive_float, help="lattice spacing [m] (default: 0.02)")
    rp.add_argument("--out", type=Path, help="output folder (default: reproduce/)")
    rp.add_argument(
        "--no-sweeps",
        action="store_true",
        help="run the five named cases only (the sweeps are 10 more runs); "
        "the sweep statements are then not measured",
    )
    every_case_set(rp)
    scheduling(rp)

    b = command(
        "bench",
        "time the solver: particle-steps per second, per-stage times, memory",
        description="Build CASE, take a warm-up of STEPS/5 steps, then time STEPS steps "
        "(a step of the case's integrator: four right-hand sides with the default RK4, two with "
        "the predictor-corrector; `rhs_per_s` counts them).",
    )
    b.add_argument("--case", default="single", help="case name")
    _dim_option(b)
    b.add_argument("--dx", type=_positive_float, default=0.005, help="lattice spacing [m]")
    b.add_argument("--h-factor", type=_positive_float, default=2.0, help="h / dx")
    b.add_argument("--steps", type=_positive_int, help="timed steps (default: 3e7 particle-steps)")
    b.add_argument("--threads", type=_positive_int, help="solver threads (default: all)")
    b.add_argument(
        "--simd",
        help="neighbour loops to time, comma-separated (avx512, avx2, scalar, each optionally "
        "+fma: with multiply_add=fused; default: avx2 where the CPU has it); several are "
        "timed in interleaved rounds",
    )
    b.add_argument(
        "--rounds", type=_positive_int, default=1, help="timed rounds per loop (median reported)"
    )
    b.add_argument("--json", action="store_true", help="print one JSON object")

    tg = command(
        "taylor-green",
        "run the Taylor-Green vortex (periodic box, laminar viscosity, docs/validation.md) and "
        "print its kinetic-energy decay against exp(-16 pi^2 nu t / L^2) and the particle "
        "disorder",
    )
    tg.add_argument("--dx", type=_positive_float, default=0.02, help="lattice spacing [m]")
    tg.add_argument("--re", type=_positive_float, default=100.0, help="Reynolds number U L / nu")
    tg.add_argument("--t-end", type=_positive_float, default=1.0, help="end time [s]")
    tg.add_argument("--samples", type=_positive_int, default=10, help="rows of the table")
    tg.add_argument(
        "--background",
        type=float,
        default=0.0,
        help="background pressure p_b [Pa] added to the initial pressure (default 0)",
    )
    tg.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a solver parameter (repeatable), e.g. --set shifting=sun2017 (default: none)",
    )
    tg.add_argument("--threads", type=_positive_int, help="solver threads (default: all cores)")
    return p


def _parse_value(text: str) -> Any:
    """A TOML value (number, bool, array, quoted string), else the bare text."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_sets(items: Sequence[str], prog: str) -> dict[str, Any]:
    """The ``--set KEY=VALUE`` options as a dict, later ones winning; each value is TOML
    (number, bool, array, quoted string), else the bare text."""
    values: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"{prog}: --set expects KEY=VALUE, got {item!r}")
        values[key.strip()] = _parse_value(text.strip())
    return values


def _scenario(args: argparse.Namespace, prog: str) -> tuple[Any, str | None]:
    """The scenario the case options describe, and the named case it is based on."""
    from . import scenarios
    from .scenarios.cases import resolve_files, split_table

    values: dict[str, Any] = {}
    case = args.case
    if args.config is not None:
        try:
            with open(args.config, "rb") as fh:
                config = tomllib.load(fh)
        except OSError as exc:
            from ._core import ConfigError

            raise ConfigError(f"cannot read config {args.config}: {exc.strerror}") from None
        except tomllib.TOMLDecodeError as exc:
            from ._core import ConfigError

            raise ConfigError(f"config {args.config} is not valid TOML: {exc}") from None
        base, values = split_table(resolve_files(config, str(Path(args.config).parent)))
        if case is not None and base is not None and case != base:
            raise UsageError(
                f"{prog}: case {case!r} on the command line but case = {base!r} in "
                f"{args.config}; give one"
            )
        case = case or base
    elif case is None:
        raise UsageError(f"{prog}: name a case (see `rsph list`) or give a --config file")
    values.update(parse_sets(args.set, prog))
    if args.dx is not None:
        values["dx"] = args.dx
    if args.t_end is not None:
        values["t_end"] = args.t_end
    if args.output_every is not None:
        values["output_every"] = args.output_every
    if args.dim is not None:
        values["dim"] = args.dim
    if getattr(args, "full_domain", False):
        values.update(symmetry_x=None, symmetry_y=None, symmetry_z=None)
    if case is None:
        return scenarios.Scenario.from_dict(values), None
    if case not in scenarios.CASES and (Path(case) / "meta.json").is_file():
        # a run folder: the case it ran (custom or named), as meta.json recorded it
        from . import io

        meta = io.read_meta(case)
        ran = scenarios.Scenario.from_dict(meta["scenario"])
        if values.get("dim", ran.dim) != ran.dim:
            raise UsageError(
                f"{prog}: --dim {values['dim']}: the run folder {case} ran a {ran.dim}D case"
            )
        return ran.replace(**values), meta.get("base_case")
    return scenarios.get(case, **values), case


def _cmd_list(args: argparse.Namespace) -> int:
    from .scenarios.cases import cases

    rows = []
    for name, make in cases(args.dim or 2).items():
        sc = make()
        n = sum(count for _, count in sc.fluid_parts())
        rows.append((name, f"{sc.dx:g}", f"{sc.t_end:.3g}", f"{n:,}", sc.description))
    head = ("case", "dx [m]", "t_end [s]", "fluid particles", "description")
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(4)]
    for row in [head, *rows]:
        cells = [row[0].ljust(widths[0])] + [row[i].rjust(widths[i]) for i in (1, 2, 3)]
        print("  ".join([*cells, row[4]]))
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    sc, case = _scenario(args, "rsph show")
    sc.validate()
    if args.toml:
        sys.stdout.write(sc.to_toml(case))
        return 0
    parts = sc.fluid_parts()
    print(f"{sc.name}: {sc.description}" if sc.description else sc.name)
    print(f"  based on: {case or '(custom case)'}")
    print(
        f"  dx = {sc.dx:g} m, h = {sc.h_factor:g} dx, t_end = {sc.t_end:g} s, "
        f"c0 = {sc.sound_speed:.4g} m/s"
    )
    if sc.dim == 3:
        print(
            f"  3D: tank {sc.inner_width:g} m (x) x {sc.inner_breadth:g} m (z), water "
            f"{sc.surface_level:g} m deep"
        )
    else:
        print(f"  tank {sc.inner_width:g} m wide, water {sc.surface_level:g} m deep")
    if sc.symmetry_planes:
        planes = ", ".join(f"{'xyz'[a]} = {c:g}" for a, c in sc.symmetry_planes)
        kept = ", ".join(f"{'xyz'[a]} < {c:g}" for a, c in sc.symmetry_planes)
        print(f"  symmetry planes {planes}: simulated {kept} (--full-domain: the whole tank)")
    print(
        "  fluid particles: "
        + ", ".join(f"{label} {n:,}" for label, n in parts)
        + f"; wall particles {len(sc.wall_particles()):,}"
    )
    for k, ob in enumerate(sc.obstacles):
        print(f"  {ob.label(k)}: {ob.shape}")
    print("  (all parameters: rsph show ... --toml)")
    return 0


def _provenance(sc: Any, base: str | None) -> dict[str, Any]:
    """meta.json entries saying where a case came from: the named case and the fields that
    differ from it (a changed case keeps its base's description unless given one)."""
    from . import scenarios

    if base not in scenarios.CASES and base not in scenarios.CASES_3D:
        return {"base_case": base, "changed_from_base": None}
    ref = scenarios.get(base, dim=sc.dim).to_dict()
    mine = sc.to_dict()
    return {"base_case": base, "changed_from_base": [k for k in mine if mine[k] != ref.get(k)]}


def _fork_changes(args: argparse.Namespace) -> dict[str, Any]:
    if (
        args.case is not None
        or args.config is not None
        or args.dx is not None
        or args.dim is not None
    ):
        what = (
            "a case"
            if args.case
            else "--config"
            if args.config
            else "--dx"
            if args.dx is not None
            else "--dim"
        )
        raise UsageError(
            f"rsph run: --from forks the parent's case; {what} cannot be given with it "
            "(change parameters with --set)"
        )
    if args.out is None:
        raise UsageError("rsph run: --from needs --out NEW (the fork's run folder)")
    changes = parse_sets(args.set, "rsph run")
    if args.t_end is not None:
        changes["t_end"] = args.t_end
    if args.output_every is not None:
        changes["output_every"] = args.output_every
    return changes


def _cmd_run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from .fork import fork, parse_from
    from .run import check_run_dir, resume_hint, run

    command = ["rsph", *argv]
    if args.parent is not None:
        changes = _fork_changes(args)
        parent, t = parse_from(args.parent)
        out = args.out
        check_run_dir(out, args.resume)
        at = "its last snapshot" if t is None else f"t = {t:g} s"
        print(f"rsph: fork of {parent} at {at} -> {out}", file=sys.stderr)
    else:
        sc, base = _scenario(args, "rsph run")
        sc.validate()
        out = args.out if args.out is not None else Path("runs") / f"{sc.name}-dx{sc.dx:g}"
        if args.out is None:
            command += ["--out", str(out)]
        check_run_dir(out, args.resume)
        print(
            f"rsph: {sc.name}, dx = {sc.dx:g} m, t_end = {sc.t_end:g} s -> {out}",
            file=sys.stderr,
        )
    try:
        if args.parent is not None:
            result = fork(
                parent,
                out,
                t=t,
                threads=args.threads,
                resume=args.resume,
                progress=not args.quiet,
                command=command,
                vtk=args.vtk == "on",
                **changes,
            )
        else:
            result = run(
                sc,
                out,
                threads=args.threads,
                resume=args.resume,
                progress=not args.quiet,
                command=command,
                record=_provenance(sc, base),
                vtk=args.vtk == "on",
            )
    except KeyboardInterrupt as exc:
        from .run import Terminated

        what = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
        print(
            f"\nrsph: {what}; last state saved in {out}/snapshots. Resume with: {resume_hint(out)}",
            file=sys.stderr,
        )
        return 143 if isinstance(exc, Terminated) else 130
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
    from .folder import RunFolder
    from .plotting import plot_run

    if not (args.run_dir / "meta.json").is_file():
        raise ConfigError(f"{args.run_dir} is not a run folder (no meta.json)")
    # verified first: a damaged folder is refused or its damage reported, never drawn silently
    folder = RunFolder.open_read(args.run_dir, what="plot")
    for note in folder.notes:
        print(f"rsph: {args.run_dir}: {note}", file=sys.stderr)
    style = {"field": args.field, "vmin": args.vmin, "vmax": args.vmax, "cmap": args.cmap}
    if args.cmap is not None:
        import matplotlib

        if args.cmap not in matplotlib.colormaps:
            raise UsageError(f"rsph plot: --cmap: got {args.cmap!r}; not a Matplotlib colour map")
    if args.movie is not None:
        if args.times is not None:
            raise UsageError("rsph plot: --movie draws every snapshot; leave out --times")
        from .plotting import plot_movie

        print(plot_movie(args.run_dir, args.movie or None, fps=args.fps, **style))
        return 0
    times = None if args.times is None else _floats("--times", args.times, prog="rsph plot")
    written = plot_run(args.run_dir, times=times, **style)
    if not written:
        raise ConfigError(f"cannot plot {args.run_dir}: nothing to draw (no snapshot, no probe)")
    for f in written:
        print(f)
    return 0


def cores_option(args: argparse.Namespace, prog: str) -> int:
    """``--cores`` (default 2), or the deprecated ``--workers`` with a warning."""
    if getattr(args, "workers_deprecated", None) is not None:
        print(f"{prog}: --workers is deprecated; use --cores (same meaning)", file=sys.stderr)
        return int(args.workers_deprecated)
    return 2 if getattr(args, "cores", None) is None else int(args.cores)


def _floats(
    option: str, text: str, count: int | None = None, prog: str = "rsph probe"
) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise UsageError(
            f"{prog}: {option}: got {text!r}; expected numbers separated by ,"
        ) from None
    if count is not None and len(values) != count:
        raise UsageError(f"{prog}: {option}: got {text!r}; expected {count} numbers")
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{prog}: {option}: got {text!r}; numbers must be finite")
    return values


def _cmd_taylor_green(args: argparse.Namespace) -> int:
    from .taylor_green import TaylorGreen

    solver = parse_sets(args.set, "rsph taylor-green")
    if args.threads is not None:
        solver["threads"] = args.threads
    try:
        case = TaylorGreen(dx=args.dx, re=args.re, background=args.background, solver=solver)
        case.initial()
    except ValueError as exc:
        raise UsageError(f"rsph taylor-green: {exc}") from None
    print(f"Taylor-Green vortex: Re = {args.re:g}, dx = {args.dx:g} m, nu = {case.nu:g} m^2/s")
    print(
        f"{'t [s]':>8} {'E/E0':>9} {'exact':>9} {'error %':>8} {'disorder':>9} "
        f"{'conc. RMS':>9} {'steps':>7}"
    )
    for r in case.run(args.t_end, args.samples):
        print(
            f"{r['t']:8.4f} {r['ke_ratio']:9.5f} {r['exact']:9.5f} {100 * r['error']:+8.2f} "
            f"{r['disorder']:9.4f} {r['concentration']:9.5f} {r['steps']:7.0f}"
        )
    return 0


def _cmd_probe(args: argparse.Namespace) -> int:
    from .results import line_points, probe_run

    if args.points is None and args.line is None:
        raise UsageError("rsph probe: give --points or --line")
    dim = _run_dim(args.run_dir)
    if args.points is not None:
        points = [_floats("--points", item, dim) for item in args.points.split(";") if item.strip()]
        if not points:
            raise UsageError(f"rsph probe: --points: got {args.points!r}; no point")
    else:
        values = _floats("--line", args.line, 2 * dim + 1)
        start, end, n = values[:dim], values[dim : 2 * dim], values[-1]
        points = line_points(start, end, n).tolist()  # type: ignore[arg-type]
    times = None if args.times is None else _floats("--times", args.times)
    out = args.out if args.out is not None else args.run_dir / "post" / "probe.parquet"
    table = probe_run(args.run_dir, points, times=times, out=out)
    n_t = table["t"].n_unique()
    print(f"{table.height} rows ({len(points)} points x {n_t} snapshots) -> {out}")
    return 0


def _run_dim(run_dir: Path) -> int:
    """The dimension of a run folder (2 when it cannot tell: probe_run then reports why)."""
    from . import io

    try:
        scenario = io.read_meta(run_dir).get("scenario") or {}
        return int(scenario.get("dim", 2))
    except (OSError, ValueError, AttributeError, TypeError):
        return 2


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
        if args.command == "show":
            return _cmd_show(args)
        if args.command == "run":
            return _cmd_run(args, argv)
        if args.command == "plot":
            return _cmd_plot(args)
        if args.command == "probe":
            return _cmd_probe(args)
        if args.command == "taylor-green":
            return _cmd_taylor_green(args)
        if args.command == "export-vtk":
            return _delegate("export", "cli_export_vtk", args)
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
    except KeyboardInterrupt as exc:
        from .run import Terminated

        print(
            "\nrsph: " + ("terminated" if isinstance(exc, Terminated) else "interrupted"),
            file=sys.stderr,
        )
        return 143 if isinstance(exc, Terminated) else 130
    except Exception as exc:  # no traceback for anyone: one line, and how to get the details
        if os.environ.get("RSPH_DEBUG"):
            raise
        where = exc.__traceback__
        while where is not None and where.tb_next is not None:
            where = where.tb_next
        at = (
            f" at {Path(where.tb_frame.f_code.co_filename).name}:{where.tb_lineno}" if where else ""
        )
        print(
            f"rsph: internal error: {type(exc).__name__}: {exc}{at} (a bug in rsph: please "
            "report it; RSPH_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
