"""`rsph.open_run`: read a finished (or stopped) run folder, and probe its snapshots afterwards.

:func:`open_run` returns a :class:`Run`: its ``meta.json``, the snapshot index, the snapshots
(lazily, as Polars frames), the probe and energy series and the walls. :func:`probe_run` (CLI
``rsph probe``) interpolates velocity and pressure at new points on every saved snapshot with
the solver's own probe code (``rsph._core.probe_particles``, the function behind the live
probes, docs/method.md §6): Shepard-normalised SPH interpolation over the fluid within ``2h``,
NaN where the point is dry. A gauge probed after the run therefore equals the live probe sample
taken at the same step, bit for bit.

Example::

    import rsph
    run = rsph.open_run("runs/single-dx0.02")
    run.times                        # snapshot times [s]
    run.snapshot(t=0.5)              # the first snapshot at or after t = 0.5 s
    run.snapshots().filter(...)      # every snapshot as one LazyFrame
    rsph.probe_run(run.path, [(1.0, 0.5)])            # a gauge, every snapshot
    rsph.probe_run(run.path, line_points((0.2, 0.3), (1.8, 0.3), 81))
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import ArrayLike, NDArray

from . import io
from ._core import ConfigError, probe_particles
from ._dim import position_columns, velocity_columns
from .folder import probe_schema
from .metrics import mirrored

__all__ = ["Run", "line_points", "open_run", "probe_run", "probe_snapshot"]


@dataclass
class Run:
    """A run folder opened for reading. Build with :func:`open_run`."""

    path: Path
    meta: dict[str, Any]
    index: list[dict[str, Any]] = field(default_factory=list)

    @property
    def dim(self) -> int:
        """2 or 3: the run's scenario ``dim`` (2 for runs written before 3D existed)."""
        scenario = self.meta.get("scenario")
        return int(scenario.get("dim", 2)) if isinstance(scenario, dict) else 2

    @property
    def times(self) -> list[float]:
        """Snapshot times [s], oldest first."""
        return [float(e["t"]) for e in self.index]

    @property
    def status(self) -> str:
        return str(self.meta.get("status", "unknown"))

    def _entry(self, i: int | None, t: float | None) -> dict[str, Any]:
        if not self.index:
            raise ConfigError(f"{self.path}: the run holds no readable snapshot")
        if (i is None) == (t is None):
            raise ConfigError("snapshot: give exactly one of i (position) or t (time [s])")
        if i is not None:
            if not -len(self.index) <= i < len(self.index):
                raise ConfigError(f"snapshot i: got {i}; the run has {len(self.index)} snapshots")
            return self.index[i]
        assert t is not None
        entry = next((e for e in self.index if e["t"] >= t - 1e-9), None)
        if entry is None:
            raise ConfigError(
                f"snapshot t: got {t:g} s; the last snapshot is at t = {self.times[-1]:g} s"
            )
        return entry

    def snapshot(self, i: int | None = None, *, t: float | None = None) -> pl.DataFrame:
        """One snapshot: by position ``i`` in the index (``-1`` is the last), or the first at
        or after time ``t`` [s]."""
        return io.read_snapshot(self.path / "snapshots" / self._entry(i, t)["file"])

    def scan(self, i: int | None = None, *, t: float | None = None) -> pl.LazyFrame:
        """One snapshot as a LazyFrame (nothing read until ``collect``)."""
        return pl.scan_parquet(self.path / "snapshots" / self._entry(i, t)["file"])

    def snapshots(self) -> pl.LazyFrame:
        """Every snapshot, concatenated (column ``t`` tells them apart), lazily."""
        if not self.index:
            raise ConfigError(f"{self.path}: the run holds no readable snapshot")
        files = [str(self.path / "snapshots" / e["file"]) for e in self.index]
        return pl.scan_parquet(files)

    @property
    def walls(self) -> pl.DataFrame:
        return io.read_walls(self.path)

    def _series(self, name: str) -> pl.DataFrame:
        p = self.path / f"{name}.parquet"
        return pl.read_parquet(p) if p.exists() else pl.DataFrame()

    @property
    def probes(self) -> pl.DataFrame:
        """The live probe samples (``probes.parquet``; empty without probes)."""
        return self._series("probes")

    @property
    def energies(self) -> pl.DataFrame:
        """Kinetic, potential and compressible energy [J per metre depth; J in 3D] per
        sample."""
        return self._series("energies")

    def probe(self, points: ArrayLike, times: Sequence[float] | None = None) -> pl.DataFrame:
        """:func:`probe_run` on this run."""
        return probe_run(self, points, times=times)

    def metrics(self, **kwargs: Any) -> pl.DataFrame:
        """:func:`rsph.impact_metrics` of this run (keyword arguments passed on)."""
        from .metrics import impact_metrics

        return impact_metrics(self.path, **kwargs)


def open_run(path: str | os.PathLike[str]) -> Run:
    """Open a run folder for reading (it must hold ``meta.json``)."""
    p = Path(path)
    if not (p / "meta.json").is_file():
        raise ConfigError(f"{p} is not a run folder (no meta.json)")
    return Run(p, io.read_meta(p), io.read_index(p))


def line_points(start: Sequence[float], end: Sequence[float], n: int) -> NDArray[np.float64]:
    """``n ≥ 2`` points evenly spaced from ``start`` to ``end`` (both included), (n, D) for
    two (x, y) or two (x, y, z) points."""
    if int(n) != n or n < 2:
        raise ConfigError(f"line n: got {n}; must be an integer >= 2")
    a, b = np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
    if (
        a.shape not in ((2,), (3,))
        or b.shape != a.shape
        or not (np.isfinite(a).all() and np.isfinite(b).all())
    ):
        raise ConfigError(
            f"line: got {start!r} to {end!r}; must be two finite (x, y) or (x, y, z) points"
        )
    s = np.linspace(0.0, 1.0, int(n))
    return a[None, :] + s[:, None] * (b - a)[None, :]


def _points(points: ArrayLike, dim: int = 2) -> NDArray[np.float64]:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1 and pts.shape == (dim,):
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != dim or len(pts) == 0:
        raise ConfigError(
            f"points: got shape {pts.shape}; must be (K, {dim}) with K >= 1 (a {dim}D run)"
        )
    if not np.isfinite(pts).all():
        raise ConfigError("points: must be finite")
    return np.ascontiguousarray(pts)


def _probe_parameters(meta: dict[str, Any], dim: int = 2) -> dict[str, Any]:
    params = meta.get("parameters", {})
    missing = [k for k in ("h", "c0", "rho0") if k not in params]
    if missing:
        raise ConfigError(f"meta.json parameters: missing {missing}; cannot probe this run")
    out: dict[str, Any] = {k: float(params[k]) for k in ("h", "c0", "rho0")}
    # Runs written before the kernel became selectable used Wendland C2.
    out["kernel"] = str(params.get("kernel", "wendland_c2"))
    # Periodic axes: the sums see the periodic images, as in the run (docs/method.md §6).
    axes = [bool(params.get(f"periodic_{a}", False)) for a in "xyz"[:dim]]
    if any(axes):
        out["periodic"] = axes
        out["domain"] = [float(v) for v in params.get("domain") or []]
    return out


def probe_snapshot(
    frame: pl.DataFrame,
    points: ArrayLike,
    *,
    h: float,
    c0: float,
    rho0: float,
    kernel: str = "wendland_c2",
    domain: Sequence[float] | None = None,
    periodic: Sequence[bool] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Velocity (K, D) and pressure (K,) at ``points`` (K, D) on one snapshot table (rows in
    particle-id order, as saved; D = 3 when it has a ``z`` column), NaN where dry; the live
    probes' code and the run's kernel (docs/method.md §6). ``periodic`` (one flag per axis)
    with the run's ``domain``: the sums see the periodic images, as in the run."""
    dim = 3 if "z" in frame.columns else 2
    pos = np.ascontiguousarray(frame.select(position_columns(dim)).to_numpy(), dtype=np.float64)
    vel = np.ascontiguousarray(frame.select(velocity_columns(dim)).to_numpy(), dtype=np.float64)
    rho = np.ascontiguousarray(frame["rho"].to_numpy(), dtype=np.float64)
    m = np.ascontiguousarray(frame["m"].to_numpy(), dtype=np.float64)
    pts = _points(points, dim)
    return probe_particles(
        pos,
        vel,
        rho,
        m,
        pts,
        h=h,
        c0=c0,
        rho0=rho0,
        kernel=kernel,
        domain=None if domain is None else [float(v) for v in domain],
        periodic=None if periodic is None else [bool(a) for a in periodic],
    )


def probe_run(
    run: Run | str | os.PathLike[str],
    points: ArrayLike,
    *,
    times: Sequence[float] | None = None,
    out: str | os.PathLike[str] | None = None,
) -> pl.DataFrame:
    """Probe a run's snapshots at ``points`` (K, 2) [m] after the run ((K, 3) for a 3D run).

    Args:
        run: a run folder or an opened :class:`Run`.
        points: the gauge points, (K, 2) or one (x, y) (3D: (K, 3) or one (x, y, z)); see
            :func:`line_points` for a line.
        times: only the snapshots first at or after each of these times [s] (default: every
            snapshot).
        out: also write the table there as Parquet.

    Returns:
        Long format, the schema of the live ``probes.parquet`` (``t, probe, x, y, u, v, p``;
        3D ``t, probe, x, y, z, u, v, w, p``) plus ``snapshot`` (its index): one row per
        snapshot and point; NaN where dry.

    A half- or quarter-domain run (symmetry planes, docs/method.md §15) is probed on its
    snapshots mirrored across the planes (:func:`rsph.metrics.mirrored`), as its metrics are:
    a point near a plane sums the mirror images, as the live probes do, and a point beyond it
    reads the mirrored flow (it once read the empty side, NaN).
    """
    r = run if isinstance(run, Run) else open_run(run)
    dim = r.dim
    pts = _points(points, dim)
    params = _probe_parameters(r.meta, dim)
    symmetry = (r.meta.get("analysis") or {}).get("symmetry") or []
    if not r.index:
        raise ConfigError(f"{r.path}: the run holds no readable snapshot")
    if times is None:
        entries = list(r.index)
    else:
        entries = []
        for t in times:
            if not math.isfinite(float(t)):
                raise ConfigError(f"times: got {t}; must be finite")
            e = r._entry(None, float(t))
            if e not in entries:
                entries.append(e)
    parts = []
    for e in entries:
        frame = mirrored(io.read_snapshot(r.path / "snapshots" / e["file"]), symmetry)
        vel, p = probe_snapshot(frame, pts, **params)
        k = len(pts)
        columns: dict[str, Any] = {
            "t": np.full(k, float(e["t"])),
            "probe": np.arange(k, dtype=np.int64),
            "p": p,
            "snapshot": np.full(k, int(e["index"]), dtype=np.int64),
        }
        columns.update({c: pts[:, a] for a, c in enumerate(position_columns(dim))})
        columns.update({c: vel[:, a] for a, c in enumerate(velocity_columns(dim))})
        schema = {**probe_schema(dim), "snapshot": pl.Int64}
        parts.append(pl.DataFrame({c: columns[c] for c in schema}, schema=schema))
    table = pl.concat(parts)
    if out is not None:
        io.write_parquet(out, table, dim=dim)
    return table
