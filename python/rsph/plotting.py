"""Figures in the style of the paper: particles coloured by pressure, tank, damping zones.

:func:`plot_run` draws every figure of a run folder into ``figures/``:
``<case>_t<time>.png`` for each figure time (the snapshot written for it), the last snapshot as
``<case>_final.png``, and ``gauge.png`` (u_x, u_y, p against time at each probe) when the
case has probes (Fig. 2 for ``single-gauge``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import polars as pl
from matplotlib.patches import Rectangle

from . import io

__all__ = ["plot_gauges", "plot_run", "plot_snapshot"]


def _marker_size(ax: Any, dx: float) -> float:
    """Scatter size [pt²] that makes a particle one ``dx`` wide on screen."""
    fig = ax.figure
    bbox = ax.get_window_extent().transformed(fig.dpi_scale_trans.inverted())
    # savefig renders at _DPI, but marker sizes are in points, so inches suffice.
    x0, x1 = ax.get_xlim()
    points_per_metre = bbox.width * 72.0 / (x1 - x0)
    return float((dx * points_per_metre) ** 2)


def plot_snapshot(
    frame: pl.DataFrame,
    walls: pl.DataFrame,
    meta: dict[str, Any],
    path: str | os.PathLike[str],
    title: str | None = None,
    p_range: tuple[float, float] | None = None,
) -> Path:
    """One particle plot coloured by pressure [Pa], with walls, damping zones and colour bar."""
    analysis = meta["analysis"]
    dx = float(analysis["dx"])
    width = float(analysis["tank"]["width"])
    wall_top = float(meta["tank"].get("wall_height") or 2.0 * analysis["tank"]["depth"])
    x, y, p = (frame[c].to_numpy() for c in ("x", "y", "p"))
    wx, wy = walls["x"].to_numpy(), walls["y"].to_numpy()
    top = max(float(np.max(y, initial=0.0)) + 0.05, analysis["tank"]["depth"] + 0.3)
    top = min(top, wall_top)
    pad = 0.05 * width
    aspect = (top + 2 * pad) / (width + 2 * pad)
    fig, ax = plt.subplots(figsize=(8.0, max(8.0 * aspect, 2.5) + 0.6), layout="constrained")
    ax.set_xlim(float(wx.min()) - pad, float(wx.max()) + pad)
    ax.set_ylim(float(wy.min()) - pad, top + pad)
    ax.set_aspect("equal")
    size = _marker_size(ax, dx)
    wall_dots = ax.scatter(wx, wy, s=size, c="0.55", marker="s", linewidths=0)
    for zone in analysis["damping"]:
        d = zone["thickness"]
        if zone["wall"] == "left":
            rect = Rectangle((zone["face"], 0.0), d, top, **_ZONE_STYLE)
        elif zone["wall"] == "right":
            rect = Rectangle((zone["face"] - d, 0.0), d, top, **_ZONE_STYLE)
        else:
            rect = Rectangle((0.0, zone["face"]), width, d, **_ZONE_STYLE)
        ax.add_patch(rect)
    lo, hi = p_range if p_range is not None else (0.0, max(float(np.percentile(p, 99.5)), 1.0))
    sc = ax.scatter(x, y, s=size, c=p, cmap="jet", vmin=lo, vmax=hi, marker="s", linewidths=0)
    ax.axhline(analysis["surface_level"], color="k", lw=0.5, ls=":", alpha=0.5)
    cbar = fig.colorbar(sc, ax=ax, shrink=0.8, pad=0.01)
    cbar.set_label("p [Pa]")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    t = float(frame["t"][0]) if frame.height else float("nan")
    ax.set_title(title or f"{meta.get('case', '')}   t = {t:.2f} s   dx = {dx:g} m")
    if analysis["damping"]:
        ax.text(
            0.01,
            0.99,
            "hatched: damping zones",
            transform=ax.transAxes,
            fontsize=7,
            va="top",
            ha="left",
            color="0.3",
        )
    # The layout moves the axes at draw time: size the markers once it has settled, a
    # little over one dx so neighbours touch without hairline gaps.
    fig.canvas.draw()
    size = 1.2 * _marker_size(ax, dx)
    wall_dots.set_sizes([size])
    sc.set_sizes([size])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    io.atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=_DPI, format="png"))
    plt.close(fig)
    return path


_DPI = 110
_ZONE_STYLE: dict[str, Any] = dict(
    facecolor="none", edgecolor="0.35", hatch="///", lw=0.6, alpha=0.6, zorder=3
)


def plot_gauges(probes: pl.DataFrame, meta: dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """u_x, u_y and p against time at every probe (the paper's Fig. 2 for one gauge)."""
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.0), sharex=True, layout="constrained")
    for _, group in probes.group_by("probe", maintain_order=True):
        g = group.sort("t")
        label = f"({g['x'][0]:g}, {g['y'][0]:g})"
        axes[0].plot(g["t"], g["u"], lw=1, label=label)
        axes[1].plot(g["t"], g["v"], lw=1, label=label)
        axes[2].plot(g["t"], g["p"], lw=1, label=label)
    axes[0].set_ylabel("u_x [m/s]")
    axes[1].set_ylabel("u_y [m/s]")
    axes[2].set_ylabel("p [Pa]")
    axes[2].set_xlabel("t [s]")
    axes[0].legend(title="gauge", fontsize=8)
    dx = meta["analysis"]["dx"]
    axes[0].set_title(f"{meta.get('case', '')}: gauge history, dx = {dx:g} m")
    for ax in axes:
        ax.grid(alpha=0.3)
    path = Path(path)
    io.atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)
    return path


def plot_run(run_dir: str | os.PathLike[str]) -> list[Path]:
    """(Re)draw every figure of a run folder; returns the files written."""
    run_dir = Path(run_dir)
    meta = io.read_meta(run_dir)
    index = io.read_index(run_dir)
    walls = io.read_walls(run_dir)
    case = meta.get("case", "run")
    out = run_dir / "figures"
    written: list[Path] = []
    if index:
        for t in meta.get("figure_times", []):
            # the snapshot written for figure time t: the first at or after it
            entry = next((e for e in index if e["t"] >= t), None)
            if entry is None:
                continue  # the run ended (or stopped) before t
            frame = io.read_snapshot(run_dir / "snapshots" / entry["file"])
            written.append(plot_snapshot(frame, walls, meta, out / f"{case}_t{t:.2f}.png"))
        frame = io.read_snapshot(run_dir / "snapshots" / index[-1]["file"])
        written.append(plot_snapshot(frame, walls, meta, out / f"{case}_final.png"))
    probes_path = run_dir / "probes.parquet"
    probes = pl.read_parquet(probes_path) if probes_path.exists() else pl.DataFrame()
    if probes.height:
        written.append(plot_gauges(probes, meta, out / "gauge.png"))
    return written
