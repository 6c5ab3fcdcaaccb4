"""`rsph.run`: run a scenario into a self-describing folder, resumable bit for bit.

Outputs are described in :mod:`rsph.io` and written by :class:`rsph.folder.RunFolder`;
this module is the schedule loop. Scheduling: samples (probes, energies) are due every
``sample_every`` from t = 0, snapshots every ``output_every``, at each figure time and at
``t_end``. Each due time ``T`` is served at the first step whose time is ``>= T`` —
``Simulation.run`` never shortens a step, so the step sequence does not depend on the output
times, and a run resumed from any snapshot (which holds the exact float64 state) retraces the
uninterrupted run exactly.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from . import io
from ._core import ConfigError, SimulationDiverged, __version__
from ._dim import position_columns, velocity_columns
from ._limits import check_run_size
from ._progress import Progress
from ._simulation import Simulation
from .folder import ENERGY_SCHEMA, PROBE_SCHEMA, RunFolder, restart_state
from .scenarios import Scenario

__all__ = ["ENERGY_SCHEMA", "PROBE_SCHEMA", "RunResult", "RunStart", "Terminated", "run"]

_EPS = 1e-12


@dataclass(frozen=True)
class RunResult:
    """What :func:`run` did. ``os.fspath(result)`` is the run folder."""

    path: Path
    status: str  # "finished" (interrupts and divergence raise)
    time: float
    n_steps: int
    wall_time_s: float
    snapshots: int

    def __fspath__(self) -> str:
        return str(self.path)


@dataclass(frozen=True)
class RunStart:
    """Where a new run starts instead of t = 0 (a fork, :func:`rsph.fork`): the saved particle
    state (``x, y, u, v, rho, m`` in id order; with ``z``, ``w`` in 3D) and the clock of the
    snapshot it comes from."""

    state: dict[str, Any]
    t: float
    n_steps: int


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _grid(every: float, t_end: float) -> list[float]:
    n = math.floor(t_end / every + 1e-9)
    return [k * every for k in range(n + 1)]


def _analysis(sc: Scenario) -> dict[str, Any]:
    planes = sc.symmetry_planes
    # The metrics see the full domain (a half or quarter run's snapshots mirrored across its
    # symmetry planes), so the damping zones are the full domain's.
    full = sc.replace(symmetry_x=None, symmetry_y=None, symmetry_z=None) if planes else sc
    out: dict[str, Any] = {
        "surface_level": sc.surface_level,
        "axis_x": sc.axis_x,
        "d": sc.drops[0].diameter if sc.drops else None,
        "dx": sc.dx,
        "damping": [
            {"wall": z.wall, "face": z.face, "thickness": z.thickness, "beta": z.beta}
            for z in full.damping
        ],
        "tank": {"width": sc.inner_width, "depth": sc.surface_level},
    }
    if sc.dim == 3:  # 2D runs keep the entries (and setup checksum) they always had
        out.update(dim=3, axis_z=sc.axis_z)
        out["tank"]["breadth"] = sc.inner_breadth
    if planes:  # symmetry planes: (axis, coordinate), the simulated side below
        out["symmetry"] = [{"axis": "xyz"[a], "at": c} for a, c in planes]
    return out


def _parameters(sc: Scenario, sim: Simulation) -> dict[str, Any]:
    params = dict(sim.params)
    params.update(
        c0=sc.sound_speed,
        c0_rule="given" if sc.c0 is not None else "10 * max(u_impact, sqrt(g H))",
        u_impact=sc.impact_speed,
        acoustic_cfl=sim.solver_params.acoustic_cfl,
        force_cfl=sim.solver_params.force_cfl,
        wall_layers=sc.wall_layers,
        n_fluid=sim.n_fluid,
        n_wall=sim.n_wall,
    )
    params.pop("threads", None)
    return {k: list(v) if isinstance(v, tuple) else v for k, v in params.items()}


def _same_setup(a: dict[str, Any], b: dict[str, Any]) -> str | None:
    """First field (other than end time and output schedule) in which two scenarios differ."""
    free = {"t_end", "output_every", "figure_times", "description"}
    for key in a:
        if key not in free and a.get(key) != b.get(key):
            return key
    return None


def setup_difference(saved: dict[str, Any], now: Scenario) -> str | None:
    """How the scenario a run folder's ``meta.json`` recorded (``saved``) differs from ``now``
    in what its results depend on (end time and output schedule aside), as the phrase
    "it was run with a different 'F' (A there, B now)", or None when it does not."""
    ours = now.to_dict()
    differs = _same_setup(saved, ours)
    if differs is None:
        return None
    return (
        f"it was run with a different {differs!r} ({saved.get(differs)!r} there, "
        f"{ours.get(differs)!r} now)"
    )


def finished(run_dir: str | Path, t_end: float, *, or_diverged: bool = False) -> bool:
    """Whether ``run_dir`` holds a run to ``t_end`` that finished (or, with ``or_diverged``,
    diverged on the way), as its ``meta.json`` says: a run that need not be run again."""
    done = ("finished", "diverged") if or_diverged else ("finished",)
    try:
        saved = json.loads((Path(run_dir) / "meta.json").read_text())
        return saved.get("status") in done and abs(float(saved["t_end"]) - t_end) < 1e-12
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return False


def check_reusable(run_dir: str | Path, sc: Scenario) -> None:
    """Raise :class:`ConfigError` when ``run_dir`` holds a run of another set-up than ``sc``.

    ``rsph reproduce`` and ``rsph sweep`` reuse a finished folder and resume an unfinished
    one; they call this for every folder before any case starts, so that a second call
    with another ``dx`` or ``--set`` into the same output folder is refused at once instead
    of reporting the old runs as the new ones. A folder without a readable ``meta.json`` is
    left to the resume, which repairs or refuses it.
    """
    run_dir = Path(run_dir)
    try:
        saved = Scenario.from_dict(json.loads((run_dir / "meta.json").read_text())["scenario"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return
    why = setup_difference(saved.to_dict(), sc)
    if why is not None:
        raise ConfigError(
            f"cannot reuse {run_dir}: {why}; give another output folder or remove this one"
        )


class _Schedule:
    """Due sample times and due snapshot times (with their reasons), both sorted."""

    def __init__(self, samples: list[float], outputs: list[tuple[float, str]]) -> None:
        self.samples, self.outputs = samples, outputs
        self.si = self.oi = 0

    def done(self) -> bool:
        return self.si >= len(self.samples) and self.oi >= len(self.outputs)

    def next_time(self) -> float:
        a = self.samples[self.si] if self.si < len(self.samples) else math.inf
        b = self.outputs[self.oi][0] if self.oi < len(self.outputs) else math.inf
        return min(a, b)

    def pop_samples(self, t: float) -> bool:
        """Drop sample times <= t; True if there were any."""
        start = self.si
        while self.si < len(self.samples) and self.samples[self.si] <= t:
            self.si += 1
        return self.si > start

    def pop_outputs(self, t: float) -> list[str]:
        reasons = []
        while self.oi < len(self.outputs) and self.outputs[self.oi][0] <= t:
            reasons.append(self.outputs[self.oi][1])
            self.oi += 1
        return reasons


class Terminated(KeyboardInterrupt):
    """SIGTERM during :func:`run`: handled like Ctrl-C (a final snapshot, status
    ``"interrupted"``), then raised; the CLI exits with status 143."""


class _InterruptGuard:
    """Ctrl-C (SIGINT) and SIGTERM land only inside ``Simulation.run``: one arriving while
    outputs are written is held until they are complete, so the saved state and series always
    agree. SIGTERM raises :class:`Terminated`, a ``KeyboardInterrupt``.

    Only active in the main thread (elsewhere signals cannot be handled and nothing changes),
    and only for signals whose handler is still Python's default.
    """

    def __init__(self) -> None:
        self.pending: type[KeyboardInterrupt] | None = None
        self.inside = False
        self.active = threading.current_thread() is threading.main_thread()
        self.previous: dict[int, Any] = {}

    def _handler(self, signum: int, frame: Any) -> None:
        exc = Terminated if signum == signal.SIGTERM else KeyboardInterrupt
        if self.inside:
            raise exc
        self.pending = self.pending or exc

    def __enter__(self) -> _InterruptGuard:
        if self.active:
            defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
            for sig, default in defaults.items():
                if signal.getsignal(sig) is default:
                    self.previous[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, previous in self.previous.items():
            signal.signal(sig, previous)
        self.previous.clear()

    @contextlib.contextmanager
    def interruptible(self) -> Iterator[None]:
        if self.pending is not None:
            raise self.pending
        self.inside = True
        try:
            yield
        finally:
            self.inside = False


class _Runner:
    """One session of a run, fresh or resumed: the simulation and its schedule loop. The
    files are written by a :class:`rsph.folder.RunFolder`."""

    def __init__(
        self,
        sc: Scenario,
        run_dir: Path,
        t_end: float,
        output_every: float,
        threads: int | None,
        progress: bool,
        resume: bool,
        command: Sequence[str] | None,
        start: RunStart | None = None,
        record: dict[str, Any] | None = None,
        vtk: bool = True,
    ) -> None:
        self.sc, self.t_end, self.output_every = sc, t_end, output_every
        self.vtk = vtk
        labels, counts = zip(*sc.fluid_parts(), strict=True) if sc.fluid_parts() else ((), ())
        self.bodies = list(labels)
        self.body = np.repeat(np.arange(len(counts), dtype=np.uint16), counts)
        self.start, self.record = start, dict(record or {})
        self.progress_enabled = progress
        self.command = list(command) if command is not None else None
        if resume and (run_dir / "meta.json").exists():
            self._load(run_dir, threads)
        elif resume and run_dir.is_dir() and any(run_dir.iterdir()):
            raise ConfigError(
                f"cannot resume {run_dir}: it has no meta.json (not a run folder, or its "
                "meta.json was deleted); choose another folder for a new run"
            )
        else:
            self._fresh(run_dir, threads)

    # -- setup ---------------------------------------------------------------------------------
    def _fresh(self, run_dir: Path, threads: int | None) -> None:
        if self.start is None:
            self.sim = self.sc.build(threads=threads)
        else:
            self.sim = self.sc.build(threads=threads, state=self.start.state)
            self.sim.set_clock(float(self.start.t), int(self.start.n_steps))
        self.sim.check_horizon(self.t_end)  # before any file is written
        meta = {
            "rsph_version": __version__,
            "case": self.sc.name,
            "description": self.sc.description,
            "status": "running",
            "command": self.command,
            "started_at": _now(),
            "finished_at": None,
            "t_end": self.t_end,
            "output_every": self.output_every,
            "sample_every": self.sc.sample_every,
            "figure_times": list(self.sc.figure_times),
            "parameters": _parameters(self.sc, self.sim),
            "tank": {
                "width": self.sc.inner_width,
                "depth": self.sc.surface_level,
                "water_width": self.sc.tank.water_width,
                "wall_height": self.sc.wall_top,
                **({} if self.sc.dim == 2 else {"breadth": self.sc.inner_breadth}),
            },
            "drops": [
                {"center": list(d.center), "diameter": d.diameter, "velocity": list(d.velocity)}
                for d in self.sc.drops
            ],
            "probes": [list(p) for p in self.sc.probe_points],
            "bodies": self.bodies,
            "outputs": {"vtk": self.vtk},
            "damping": _analysis(self.sc)["damping"],
            "analysis": _analysis(self.sc),
            "scenario": self.sc.to_dict(),
            "n_fluid": self.sim.n_fluid,
            "n_wall": self.sim.n_wall,
            "threads": self.sim.threads,
            "steps": 0,
            "sim_time": 0.0,
            "wall_time_s": 0.0,
            "particle_steps_per_s": None,
            "sessions": [],
            "host": {
                "python": platform.python_version(),
                "machine": platform.machine(),
                "cpus": os.cpu_count(),
            },
        }
        meta.update(self.record)
        self.folder = RunFolder.create(run_dir, meta, self.sim.wall_positions)
        self.wall_before = 0.0

    def _load(self, run_dir: Path, threads: int | None) -> None:
        # verifies meta.json, the index and the newest snapshot; repairs what it can
        self.folder = folder = RunFolder.open_resume(run_dir)
        meta = folder.meta
        try:
            saved = Scenario.from_dict(meta["scenario"])
        except (ConfigError, TypeError, ValueError, KeyError, AttributeError) as exc:
            raise ConfigError(
                f"cannot resume {run_dir}: meta.json holds no valid scenario ({exc})"
            ) from None
        why = setup_difference(saved.to_dict(), self.sc)
        if why is not None:
            raise ConfigError(f"cannot resume {run_dir}: {why}")
        last, state = folder.last_state()
        self.sim = self.sc.build(threads=threads, state=state)
        self.sim.set_clock(float(last["t"]), int(last["n_steps"]))
        self.sim.check_horizon(self.t_end)
        folder.load_series(self.sim.time)
        if folder.series_damage is not None or folder.damaged:
            self._replay(threads)
        folder.repair_walls(self.sim.wall_positions)
        meta.update(
            status="running",
            t_end=self.t_end,
            output_every=self.output_every,
            figure_times=list(self.sc.figure_times),
            threads=self.sim.threads,
            scenario=self.sc.to_dict(),
        )
        if folder.notes:
            meta.setdefault("repairs", []).append({"at": _now(), "notes": list(folder.notes)})
        self.wall_before = float(meta.get("wall_time_s", 0.0))

    def _replay(self, threads: int | None) -> None:
        """Recompute what is damaged by re-running steps (the step sequence is deterministic):
        damaged snapshots are rewritten at their step; damaged series are rebuilt by replaying
        from the start. The replay must end on the resumed state bit for bit."""
        folder, last = self.folder, self.folder.index[-1]
        series = folder.series_damage is not None
        by_step = {int(e["n_steps"]): e for e in folder.index if int(e["index"]) in folder.damaged}
        first = folder.index[0]
        start: dict[str, Any] | None = None  # None: the scenario's t = 0 build
        if not series:
            # from the newest intact snapshot before the first damaged one
            k0 = min(folder.damaged)
            for e in reversed(folder.index):
                if int(e["index"]) < k0 and folder._verify_entry(e, full=True) is None:
                    start = e
                    break
        if start is None and "parent" in folder.meta:
            start = first  # a fork starts from its snapshot 0
            if int(first["index"]) in folder.damaged:
                raise ConfigError(
                    f"cannot resume {folder.path}: the fork's first snapshot is damaged "
                    f"({folder.damaged[int(first['index'])]}) and cannot be recomputed"
                )
        what = "series and snapshots" if series and by_step else "series" if series else "snapshots"
        if series:
            folder.notes.append(
                f"{folder.series_damage}: rebuilding energies and probes by replaying the run "
                f"from t = {0.0 if start is None else start['t']:.6g} s to t = {last['t']:.6g} s"
            )
        resumed = self.sim
        if start is None:
            sim = self.sc.build(threads=threads)
        else:
            frame = pl.read_parquet(folder.snapshots / start["file"])
            state = restart_state(start, frame, self.sc.dim)
            sim = self.sc.build(threads=threads, state=state)
            sim.set_clock(float(start["t"]), int(start["n_steps"]))
        self.sim = sim
        t0 = sim.time
        grid = _grid(self.sc.sample_every, float(last["t"])) if series else []
        samples = [t for t in grid if start is None or t > t0 + _EPS]
        pending = _Schedule(samples, [])
        end = int(last["n_steps"]) if series else max(by_step)
        while True:
            if series and pending.pop_samples(sim.time):
                self._sample()
            entry = by_step.get(sim.n_steps)
            if entry is not None:
                folder.rewrite_snapshot(entry, self._frame(), sim.wall_pressure)
            if sim.n_steps >= end:
                break
            sim.step(1)
        if series:
            same = all(
                np.array_equal(getattr(sim, a), getattr(resumed, a))
                for a in ("positions", "velocities", "density", "mass")
            )
            if not (same and sim.time == resumed.time and sim.n_steps == resumed.n_steps):
                raise ConfigError(
                    f"cannot resume {folder.path}: replaying the run did not reproduce its "
                    f"snapshot {last['file']}; the folder is inconsistent"
                )
            folder.series_damage = None
        else:
            self.sim = resumed
        steps = sim.n_steps - (0 if start is None else int(start["n_steps"]))
        folder.notes.append(f"recomputed the damaged {what} by replaying {steps} steps")

    # -- outputs -------------------------------------------------------------------------------
    def _sample(self) -> None:
        sim, t = self.sim, self.sim.time
        e, out = sim.energies(), sim.outflow
        energy = {
            "t": t,
            "n_steps": sim.n_steps,
            "kinetic": e["kinetic"],
            "potential": e["potential"],
            "compressible": e["compressible"],
            "removed_count": out["count"],
            **{f"removed_{c}": out[c] for c in ("mass", "kinetic", "potential", "compressible")},
            "max_mach": sim.max_mach,
        }
        probes = []
        if self.sc.probe_points:
            pts = np.asarray(self.sc.probe_points, dtype=np.float64)
            vel, p = sim.probe(pts)
            where, speed = position_columns(self.sc.dim), velocity_columns(self.sc.dim)
            probes = [
                {
                    "t": t,
                    "probe": k,
                    **{c: pts[k, a] for a, c in enumerate(where)},
                    **{c: vel[k, a] for a, c in enumerate(speed)},
                    "p": p[k],
                }
                for k in range(len(pts))
            ]
        self.folder.add_sample(energy, probes)

    def _snapshot(self, reason: str) -> None:
        sim = self.sim
        if self.folder.has_snapshot_at(sim.n_steps):
            self.folder.add_reason(reason)
            return
        self.folder.write_snapshot(
            self._frame(),
            sim.time,
            sim.n_steps,
            reason,
            wall_pressure=sim.wall_pressure,
            history={"outflow": sim.outflow, "max_speed": sim.max_speed},
        )
        self._write_meta()

    def _frame(self, *, surface: bool = True) -> pl.DataFrame:
        """The snapshot of the current state; ``surface``: run the free-surface detection
        (only at output times: it costs about one neighbour pass). Not for a diverged state."""
        sim = self.sim
        ids = sim.particle_ids
        body = self.body[ids] if len(ids) and len(self.body) > ids[-1] else None
        return io.snapshot_frame(
            sim.time,
            sim.positions,
            sim.velocities,
            sim.pressure,
            sim.density,
            sim.mass,
            body,
            surface=sim.free_surface() if surface else None,
            ids=ids,
        )

    def _write_meta(self, status: str | None = None) -> None:
        sim, meta = self.sim, self.folder.meta
        wall = self.wall_before + (time.perf_counter() - self.session_start)
        if status is not None:
            meta["status"] = status
        steps = sim.n_steps
        meta.update(
            steps=steps,
            sim_time=sim.time,
            # open faces (docs/method.md §14): what left, cumulative; the fluid still in the box
            outflow=sim.outflow,
            n_fluid_now=sim.n_fluid,
            # the largest |u| and |u|/c0 at any step end so far (docs/method.md §14)
            max_speed=sim.max_speed,
            max_mach=sim.max_mach,
            wall_time_s=wall,
            particle_steps_per_s=(sim.n_fluid + sim.n_wall) * steps / wall if wall > 0 else None,
        )
        session = dict(
            self.session,
            ended_at=_now(),
            to_t=sim.time,
            steps=steps - self.steps0,
            wall_time_s=time.perf_counter() - self.session_start,
        )
        meta["sessions"] = [*self.sessions_before, session]
        self.folder.write_meta()

    def _serve(self, pending: _Schedule) -> None:
        """Sample once and snapshot once for everything due at or before the current time."""
        t = self.sim.time
        if pending.pop_samples(t):
            self._sample()
        reasons = pending.pop_outputs(t)
        if reasons:
            self._snapshot("+".join(dict.fromkeys(reasons)))

    # -- the loop ------------------------------------------------------------------------------
    def execute(self) -> RunResult:
        sim, sc = self.sim, self.sc
        t0 = sim.time
        self.steps0 = sim.n_steps
        self.session_start = time.perf_counter()
        self.sessions_before = list(self.folder.meta.get("sessions", []))
        self.session = {"started_at": _now(), "from_t": t0, "threads": sim.threads}
        resumed = bool(self.folder.index) or self.start is not None
        after = (lambda t: t > t0 + _EPS) if resumed else (lambda t: True)
        if self.start is not None and not self.folder.index:
            self._snapshot("fork")  # the state the fork starts from, as its snapshot 0
        samples = [t for t in _grid(sc.sample_every, self.t_end) if after(t)]
        outputs = {t: "output" for t in _grid(self.output_every, self.t_end)}
        for t in sc.figure_times:
            outputs[t] = "figure"
        outputs[self.t_end] = "end"
        due = sorted((t, r) for t, r in outputs.items() if after(t) and t <= self.t_end)
        bar = Progress(t0, self.t_end, sim.n_steps, enabled=self.progress_enabled)
        pending = _Schedule(samples, due)
        guard = _InterruptGuard()
        try:
            with guard:
                while not pending.done():
                    if sim.time < pending.next_time():
                        with guard.interruptible():
                            sim.run(pending.next_time())
                    self._serve(pending)
                    bar.update(sim.time, sim.n_steps)
        except KeyboardInterrupt:
            bar.close()
            # Ctrl-C can arrive after the step that reached a due time: serve it first, so
            # everything up to the saved state is on disk when resume skips past it.
            self._serve(pending)
            self._snapshot("interrupt")
            self._write_meta("interrupted")
            raise
        except SimulationDiverged as exc:
            bar.close()
            # the state as it was when the check failed, for inspection (not for resume)
            try:
                saved: str | None = self.folder.write_diverged(
                    self._frame(surface=False), sim.wall_pressure
                )
            except (OSError, ValueError, pl.exceptions.PolarsError):
                saved = None
            self.folder.meta["diverged"] = {
                "step": exc.step,
                "time": exc.time,
                "particle": exc.particle,
                "reason": exc.reason,
                "file": saved,
            }
            self.folder.write_series()
            self._write_meta("diverged")
            raise
        bar.update(sim.time, sim.n_steps, force=True)
        bar.close()
        self.folder.meta["finished_at"] = _now()
        self._write_meta("finished")
        return RunResult(
            self.folder.path,
            "finished",
            sim.time,
            sim.n_steps,
            float(self.folder.meta["wall_time_s"]),
            len(self.folder.index),
        )


def run(
    scenario: Scenario,
    out_dir: str | os.PathLike[str],
    t_end: float | None = None,
    output_every: float | None = None,
    threads: int | None = None,
    resume: bool = False,
    progress: bool = True,
    figures: bool = True,
    command: Sequence[str] | None = None,
    *,
    start: RunStart | None = None,
    record: dict[str, Any] | None = None,
    vtk: bool = True,
) -> RunResult:
    """Run ``scenario`` into the folder ``out_dir`` (created; must be empty unless resuming).

    Args:
        scenario: what to run (see :mod:`rsph.scenarios`).
        out_dir: the run folder itself.
        t_end: end time [s]; default ``scenario.t_end``.
        output_every: snapshot interval [s]; default ``scenario.output_every``.
        threads: solver threads (None: all cores); results do not depend on it.
        resume: continue the run in ``out_dir`` from its last snapshot (a folder without
            ``meta.json`` starts fresh). The scenario must match the saved one except for
            the end time and output schedule.
        progress: draw a progress bar on stderr.
        figures: draw the figures at the end (see :mod:`rsph.plotting`).
        command: the command line to record in ``meta.json`` (the CLI passes its own).
        start: start from this saved state and clock instead of t = 0 (see :func:`rsph.fork`);
            outputs are due after its time, and its state is written as snapshot 0.
        record: extra ``meta.json`` entries of a fresh run (e.g. ``base_case``, ``parent``).
        vtk: also write the ParaView files (``particles.pvd``, ``vtk/``); without them a run
            folder is about half the size, and ``rsph export-vtk`` makes them later. A resumed
            run keeps its folder's choice.

    Returns:
        A :class:`RunResult`; ``os.fspath`` of it is the run folder.

    Raises:
        ConfigError: bad scenario, non-empty folder without ``resume``, mismatched resume.
        SimulationDiverged: the solver blew up; the folder keeps the snapshots so far and
            ``meta.json`` says where (status ``"diverged"``); the state at divergence is in
            ``snapshots/diverged.parquet`` (outside the index: resume starts from the last
            good snapshot).
        KeyboardInterrupt: after writing a final snapshot (status ``"interrupted"``); resume
            with ``resume=True``.
    """
    if not isinstance(scenario, Scenario):
        raise ConfigError(f"scenario: got {type(scenario).__name__}; must be an rsph Scenario")
    scenario.validate()
    run_dir = Path(out_dir)
    t_end = scenario.t_end if t_end is None else t_end
    output_every = scenario.output_every if output_every is None else output_every
    scenario = scenario.replace(t_end=t_end, output_every=output_every)
    scenario.validate()
    check_run_dir(run_dir, resume)
    check_run_size(scenario, float(t_end), float(output_every), run_dir)
    runner = _Runner(
        scenario,
        run_dir,
        float(t_end),
        float(output_every),
        threads,
        progress,
        resume,
        command,
        start=start,
        record=record,
        vtk=vtk,
    )
    for note in runner.folder.notes:
        print(f"rsph: {run_dir}: {note}", file=sys.stderr)
    result = runner.execute()
    if figures:
        from .plotting import plot_run

        plot_run(run_dir)
    return result


def check_run_dir(run_dir: Path, resume: bool) -> None:
    """Refuse a run folder that is a file, or not empty without ``resume``."""
    if run_dir.exists() and not run_dir.is_dir():
        raise ConfigError(f"output folder {run_dir} exists and is not a folder")
    if run_dir.is_dir() and any(run_dir.iterdir()) and not resume:
        raise ConfigError(
            f"output folder {run_dir} exists and is not empty; "
            "pass resume=True (--resume) to continue it, or choose another folder"
        )


def resume_hint(run_dir: str | os.PathLike[str]) -> str:
    """How to continue an interrupted run, for messages."""
    try:
        cmd = io.read_meta(run_dir).get("command")
    except (OSError, ValueError):
        cmd = None
    if cmd:
        args = [a for a in cmd if a != "--resume"]
        return " ".join([*args, "--resume"])
    return f"rsph.run(scenario, {os.fspath(run_dir)!r}, resume=True)"
