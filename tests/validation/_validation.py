"""Shared code of the validation tier: reference data, cached runs, measured quantities.

The tests (``test_validate_*.py``) and the script that draws ``docs/validation.md``'s figures
(``make_validation_figures.py``) both use it, so a number in the docs is the number the tests
check.

Environment:

* ``RSPH_VALIDATION_FULL=1`` runs the finer resolutions too (minutes to hours; on demand).
* ``RSPH_VALIDATION_DIR=/some/dir`` keeps the run folders there and reuses finished ones
  (default: a temporary folder, removed at the end of the session).
* ``RSPH_VALIDATION_DATA`` overrides where the reference CSVs are
  (default: ``shared/validation-data`` next to the repository, or inside it).
"""

from __future__ import annotations

import atexit
import functools
import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import polars as pl
from numpy.typing import NDArray

import rsph

REPO = Path(__file__).resolve().parents[2]
G = 9.81
RHO0 = 1000.0

#: Dam break (Buchner 2002 / Marrone et al. 2011): column height [m].
DB_H = 0.6
#: Martin & Moyce column width used by ``rsph.scenarios`` [m] (the experiment: 0.05715 m;
#: the flow is inviscid and scale-free in Z = x/a, T = t sqrt(2g/a)).
MM_A = 0.5


def full() -> bool:
    return os.environ.get("RSPH_VALIDATION_FULL", "") not in ("", "0")


def data_dir() -> Path:
    given = os.environ.get("RSPH_VALIDATION_DATA")
    candidates = [Path(given)] if given else []
    # The repository carries a copy (tests/validation/data, byte-identical to shared/, each
    # file's first comment line naming its source), so a fresh clone validates on its own.
    candidates += [
        Path(__file__).resolve().parent / "data",
        REPO / "shared" / "validation-data",
        REPO.parent / "shared" / "validation-data",
    ]
    for path in candidates:
        if path.is_dir():
            return path
    raise FileNotFoundError(
        "reference data not found; set RSPH_VALIDATION_DATA to shared/validation-data"
    )


def reference(name: str) -> pl.DataFrame:
    """A reference CSV as stored (its ``#`` provenance lines skipped), every column a float.

    Some files pad values with a space after the comma; those columns are parsed here.
    """
    frame = pl.read_csv(data_dir() / name, comment_prefix="#")
    frame = frame.rename({c: c.strip() for c in frame.columns})
    return frame.with_columns(
        pl.col(pl.String).str.strip_chars().cast(pl.Float64), pl.exclude(pl.String).cast(pl.Float64)
    )


@functools.cache
def _runs_root() -> Path:
    given = os.environ.get("RSPH_VALIDATION_DIR")
    if given:
        root = Path(given)
        root.mkdir(parents=True, exist_ok=True)
        return root
    root = Path(tempfile.mkdtemp(prefix="rsph-validation-"))
    atexit.register(shutil.rmtree, root, ignore_errors=True)
    return root


@functools.cache
def run_case(name: str, dx: float, t_end: float | None = None, threads: int = 2) -> Path:
    """Run folder of a named case at ``dx`` (run once per session, or reused if finished)."""
    sc = rsph.scenarios.get(name, dx=dx)
    t_end = sc.t_end if t_end is None else t_end
    run_dir = _runs_root() / f"{name}-dx{dx:g}-t{t_end:g}"
    meta = run_dir / "meta.json"
    if meta.exists() and json.loads(meta.read_text()).get("status") == "finished":
        return run_dir
    rsph.run(sc, run_dir, t_end=t_end, threads=threads, resume=True, progress=False, figures=False)
    return run_dir


def snapshots(run_dir: Path) -> list[pl.DataFrame]:
    index = json.loads((run_dir / "snapshots" / "index.json").read_text())
    return [pl.read_parquet(run_dir / "snapshots" / e["file"]) for e in index]


def main_body(frame: pl.DataFrame, dx: float) -> pl.DataFrame:
    """The largest cluster of particles linked closer than 1.5 dx (as in :mod:`rsph.metrics`)."""
    pos = np.column_stack([frame["x"].to_numpy(), frame["y"].to_numpy()])
    labels = rsph.cluster_labels(pos, 1.5 * dx).astype(np.int64)
    biggest = np.bincount(labels).argmax()
    return frame.filter(pl.Series(labels == biggest))


# -- errors -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CurveError:
    """Ours against a reference curve, sampled at the reference's own abscissae in a window."""

    rms: float
    peak_ours: float
    peak_ref: float
    t_peak_ours: float
    t_peak_ref: float
    n: int

    @property
    def peak_error(self) -> float:
        """Relative error of the window's maximum."""
        return (self.peak_ours - self.peak_ref) / self.peak_ref


def curve_error(
    t: NDArray[np.float64],
    ours: NDArray[np.float64],
    t_ref: NDArray[np.float64],
    ref: NDArray[np.float64],
    window: tuple[float, float],
) -> CurveError:
    keep = (t_ref >= window[0]) & (t_ref <= window[1]) & np.isfinite(ref)
    tr, r = t_ref[keep], ref[keep]
    o = np.interp(tr, t, ours)
    i, j = int(np.argmax(o)), int(np.argmax(r))
    return CurveError(
        rms=float(np.sqrt(np.mean((o - r) ** 2))),
        peak_ours=float(o[i]),
        peak_ref=float(r[j]),
        t_peak_ours=float(tr[i]),
        t_peak_ref=float(tr[j]),
        n=int(keep.sum()),
    )


def moving_average(t: NDArray[np.float64], y: NDArray[np.float64], width: float) -> NDArray:
    """Centred running mean over ``width`` (same units as ``t``; uniform sampling assumed)."""
    if len(t) < 2:
        return y.copy()
    n = max(1, round(width / float(np.median(np.diff(t)))))
    if n <= 1:
        return y.copy()
    kernel = np.ones(n) / n
    padded = np.pad(y, (n // 2, n - 1 - n // 2), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


# -- dam break ----------------------------------------------------------------------------------
def wall_pressure(run_dir: Path, y: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Far-wall sensor at height ``y``: ``T = t sqrt(g/H)``, ``P = p / (rho0 g H)``.

    A sensor with no fluid neighbour reads NaN (dry wall); that is zero pressure here.
    """
    probes = pl.read_parquet(run_dir / "probes.parquet")
    q = probes.filter((pl.col("y") - y).abs() < 1e-9).sort("t")
    if q.height == 0:
        raise KeyError(f"{run_dir}: no wall probe at y = {y}")
    t = q["t"].to_numpy() * math.sqrt(G / DB_H)
    p = np.nan_to_num(q["p"].to_numpy(), nan=0.0) / (RHO0 * G * DB_H)
    return t, p


def impact_time(t: NDArray[np.float64], p: NDArray[np.float64], level: float = 0.1) -> float:
    """First time the signal exceeds ``level``."""
    above = np.flatnonzero(p > level)
    return float(t[above[0]]) if above.size else math.nan


# -- Martin & Moyce -----------------------------------------------------------------------------
def collapse_history(run_dir: Path, a: float = MM_A) -> pl.DataFrame:
    """Front and residual height of the collapsing column against time.

    ``Z = x_front / a`` with ``x_front`` the right-most main-body particle centre + dx/2
    (detached spray is not the front), ``T = t sqrt(2g/a)``; ``H_res`` = top of the liquid at
    the back wall (particles within 2 dx of it, centre + dx/2) over the initial height 2a,
    ``tau = t sqrt(g/a)``.
    """
    meta = json.loads((run_dir / "meta.json").read_text())
    dx = float(meta["analysis"]["dx"])
    rows = []
    for frame in snapshots(run_dir):
        body = main_body(frame, dx)
        t = float(frame["t"][0])
        back = body.filter(pl.col("x") < 2 * dx)
        top = float(back["y"].max()) + 0.5 * dx if back.height else 0.0
        rows.append(
            {
                "t": t,
                "T": t * math.sqrt(2 * G / a),
                "Z": (float(body["x"].max()) + 0.5 * dx) / a,
                "tau": t * math.sqrt(G / a),
                "H_res": top / (2 * a),
            }
        )
    return pl.DataFrame(rows).sort("t")


# -- still tank ---------------------------------------------------------------------------------
def compressible_hydrostatic(depth_below: NDArray[np.float64], c0: float) -> NDArray:
    """Exact pressure of a column at rest under the linear EOS ``p = c0² (rho − rho0)``.

    ``dp/dy = −rho g`` with ``rho = rho0 + p/c0²`` gives ``p = rho0 c0² (exp(g s / c0²) − 1)``
    at depth ``s`` below a surface where ``p = 0``.
    """
    return RHO0 * c0**2 * np.expm1(G * depth_below / c0**2)
