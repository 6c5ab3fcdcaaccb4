"""Draw ``docs/figures/validation_*.png`` and print the error tables of ``docs/validation.md``.

Parameters at the top; the runs come from :func:`_validation.run_case` (set
``RSPH_VALIDATION_DIR`` to reuse the test tier's run folders)::

    RSPH_VALIDATION_DIR=/tmp/val nice -n 10 python tests/validation/make_validation_figures.py
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import polars as pl

sys.path.insert(0, str(Path(__file__).parent))
from _validation import (
    DB_H,
    MM_A,
    RHO0,
    G,
    collapse_history,
    compressible_hydrostatic,
    curve_error,
    moving_average,
    reference,
    run_case,
    snapshots,
    wall_pressure,
)

import rsph

OUT = Path(__file__).resolve().parents[2] / "docs" / "figures"
DAM_BREAK_N = (20, 40, 80)  # H/dx
MARTIN_MOYCE_N = (20, 40)  # a/dx
STILL_TANK_DX = 0.04
DROP_DX = (0.02, 0.01, 0.005)  # single and vertical; 0.005 takes ~30 min per case here
DPI = 80
COLOURS = ("tab:blue", "tab:red", "tab:purple")
SMOOTH = 0.1


def dam_break() -> None:
    runs = {n: run_case("dam-break", DB_H / n) for n in DAM_BREAK_N}
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), layout="constrained")
    print("\n## dam break: Buchner P1/P2 sensors (smoothed 0.1 in T)")
    print(
        "| H/dx | sensor | window T | vs | RMS | peak ours | peak ref | T peak ours | T peak ref |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for ax, (y, name) in zip(axes, ((0.160, "P1"), (0.584, "P2")), strict=True):
        marrone = reference(f"trixi_marrone2011_sim_{name}.csv")
        buchner = reference(f"trixi_buchner2002_exp_{name}.csv")
        ax.plot(buchner["time"], buchner[name], "k.", ms=3, label="Buchner 2002 (exp.)")
        ax.plot(marrone["time"], marrone["h80"], "g-", lw=1, label="Marrone 2011 H/dx = 80")
        ax.plot(marrone["time"], marrone["h320"], "g--", lw=1, label="Marrone 2011 H/dx = 320")
        for n, colour in zip(DAM_BREAK_N, COLOURS, strict=False):
            t, p = wall_pressure(runs[n], y)
            ps = moving_average(t, p, SMOOTH)
            ax.plot(t, p, color=colour, lw=0.4, alpha=0.3)
            ax.plot(t, ps, color=colour, lw=1.3, label=f"rsph H/dx = {n} (smoothed)")
            windows = ((2.0, 7.3), (2.6, 4.5), (4.5, 5.8), (4.0, 6.0), (5.8, 7.3))
            for w in windows:
                for label, tr, pr in (
                    ("Buchner", buchner["time"], buchner[name]),
                    ("Marrone 80", marrone["time"], marrone["h80"]),
                ):
                    e = curve_error(t, ps, tr.to_numpy(), pr.to_numpy(), w)
                    if e.n:
                        print(
                            f"| {n} | {name} ({y} m) | {w[0]}–{w[1]} | {label} | {e.rms:.3f} "
                            f"| {e.peak_ours:.2f} | {e.peak_ref:.2f} | {e.t_peak_ours:.2f} "
                            f"| {e.t_peak_ref:.2f} |"
                        )
        ax.set(xlim=(2, 8), ylim=(-0.6, 1.6), xlabel="t sqrt(g/H)", ylabel="p / (ρ g H)")
        ax.set_title(f"far wall, {name} at y = {y} m")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    fig.savefig(OUT / "validation_dam_break_buchner.png", dpi=DPI)
    plt.close(fig)

    fig, axes = plt.subplots(2, 2, figsize=(9, 6), layout="constrained", sharex=True)
    print("\n## dam break: TrixiParticles WCSPH sensors (both smoothed, p clipped >= 0)")
    print("| H/dx | sensor y | vs | RMS T in 2–7.5 | RMS T in 4–6 | peak ours | peak ref |")
    print("|---|---|---|---|---|---|---|")
    refs = {k: reference(f"trixi_wcsph_deltasph_H{k}.csv") for k in (40, 80)}
    scale = math.sqrt(G / DB_H)
    for ax, (col, y) in zip(
        axes.ravel(), (("P1", 0.006), ("P2", 0.030), ("P3", 0.060), ("P4", 0.160)), strict=True
    ):
        for k, style in ((40, "g-"), (80, "k-")):
            tr = refs[k]["time"].to_numpy() * scale
            pr = moving_average(tr, refs[k][col].to_numpy() / (RHO0 * G * DB_H), SMOOTH)
            ax.plot(tr, pr, style, lw=1, label=f"TrixiParticles H/dx = {k}")
        for n, colour in zip(DAM_BREAK_N, COLOURS, strict=False):
            t, p = wall_pressure(runs[n], y)
            ps = moving_average(t, np.maximum(p, 0), SMOOTH)
            ax.plot(t, ps, color=colour, lw=1.1, label=f"rsph H/dx = {n}")
            for k in (40, 80):
                tr = refs[k]["time"].to_numpy() * scale
                pr = moving_average(tr, refs[k][col].to_numpy() / (RHO0 * G * DB_H), SMOOTH)
                e = curve_error(t, ps, tr, pr, (2.0, 7.5))
                e2 = curve_error(t, ps, tr, pr, (4.0, 6.0))
                print(
                    f"| {n} | {y} m | Trixi {k} | {e.rms:.3f} | {e2.rms:.3f} | "
                    f"{e.peak_ours:.2f} | {e.peak_ref:.2f} |"
                )
        ax.set(xlim=(2, 8), title=f"y = {y * 1000:.0f} mm", ylabel="p / (ρ g H)")
        ax.grid(alpha=0.3)
    axes[1, 0].set_xlabel("t sqrt(g/H)")
    axes[1, 1].set_xlabel("t sqrt(g/H)")
    axes[0, 0].legend(fontsize=7)
    fig.savefig(OUT / "validation_dam_break_trixi.png", dpi=DPI)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
    print("\n## dam break: front (max particle x) vs TrixiParticles, t <= 0.6 s")
    for k, style in ((40, "g-"), (80, "k-")):
        ax.plot(refs[k]["time"], refs[k]["max_x"] / DB_H, style, lw=1, label=f"Trixi H/dx = {k}")
    for n, colour in zip(DAM_BREAK_N, COLOURS, strict=False):
        frames = snapshots(runs[n])
        t = np.array([f["t"][0] for f in frames])
        x = np.array([f["x"].max() for f in frames])
        ax.plot(t, x / DB_H, color=colour, lw=1.1, label=f"rsph H/dx = {n}")
        keep = t <= 0.6
        ref = refs[80 if n >= 80 else 40]
        e = x[keep] - np.interp(t[keep], ref["time"].to_numpy(), ref["max_x"].to_numpy())
        rms, worst = np.sqrt(np.mean(e**2)) / DB_H, np.abs(e).max() / DB_H
        print(f"H/dx = {n} (vs Trixi {80 if n >= 80 else 40}): RMS {rms:.3f} H, max {worst:.3f} H")
    ax.set(xlim=(0, 0.7), xlabel="t [s]", ylabel="front x / H", title="dam-break surge front")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(OUT / "validation_dam_break_front.png", dpi=DPI)
    plt.close(fig)


def martin_moyce() -> None:
    hist = {n: collapse_history(run_case("martin-moyce", MM_A / n, 1.0)) for n in MARTIN_MOYCE_N}
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
    for name, (tc, zc), marker in (
        ("ocellaris_martin_moyce_front.csv", ("T", "Z"), "ko"),
        ("pysph_martin_moyce_n2_2_a2.25in.csv", ("T", "Z"), "ks"),
        ("openmps_martin_moyce_1952_a2.25in.csv", ("t", "z"), "k^"),
    ):
        r = reference(name)
        axes[0].plot(r[tc], r[zc], marker, ms=4, mfc="none", label=name.split("_")[0])
    res = reference("ocellaris_martin_moyce_residual_height.csv")
    axes[1].plot(res["tau"], res["H"], "ko", ms=4, mfc="none", label="Martin & Moyce")
    for n, colour in zip(MARTIN_MOYCE_N, COLOURS, strict=False):
        h = hist[n]
        axes[0].plot(h["T"], h["Z"], color=colour, label=f"rsph a/dx = {n}")
        axes[1].plot(h["tau"], h["H_res"], color=colour, label=f"rsph a/dx = {n}")
    axes[0].set(xlim=(0, 4), ylim=(1, 5), xlabel="T = t sqrt(2g/a)", ylabel="Z = x/a")
    axes[0].set_title("surge front")
    axes[1].set(xlim=(0, 4.5), xlabel="τ = t sqrt(g/a)", ylabel="h / 2a")
    axes[1].set_title("residual column height")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.savefig(OUT / "validation_martin_moyce.png", dpi=DPI)
    plt.close(fig)


def still_tank() -> None:
    run_dir = run_case("still-tank", STILL_TANK_DX, 10.0)
    c0 = float(json.loads((run_dir / "meta.json").read_text())["parameters"]["c0"])
    frames = snapshots(run_dir)
    late = pl.concat([f for f in frames if f["t"][0] >= 9.0])
    col = (
        late.filter((pl.col("x") - 1.0).abs() < STILL_TANK_DX)
        .group_by("id")
        .agg(pl.col("y").mean(), pl.col("p").mean())
        .sort("y")
    )
    y, p = col["y"].to_numpy(), col["p"].to_numpy()
    depth = 1.0 - y
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
    scale = RHO0 * G
    axes[0].plot((p - scale * depth) / scale, y, "o", ms=3, label="rsph − ρ0 g (H − y)")
    axes[0].plot(
        (compressible_hydrostatic(depth, c0) - scale * depth) / scale,
        y,
        "k-",
        label="exact linear-EOS column − ρ0 g (H − y)",
    )
    axes[0].set(xlabel="pressure excess / (ρ0 g) [m]", ylabel="y [m]")
    axes[0].set_title("x = 1 m, mean over t in [9, 10] s")
    axes[0].legend(fontsize=7)
    tops = [(f["t"][0], f["y"].max() + STILL_TANK_DX / 2 - 1.0) for f in frames]
    surf = [
        (f["t"][0], f.filter(pl.col("y") > 1.0 - 2 * STILL_TANK_DX)["rho"].mean()) for f in frames
    ]
    axes[1].plot([a for a, _ in tops], [1000 * b for _, b in tops], label="free surface − H [mm]")
    axes[1].plot([a for a, _ in surf], [b - RHO0 for _, b in surf], label="top-rows ρ − ρ0 [kg/m³]")
    axes[1].set(xlabel="t [s]", title=f"still tank, dx = {STILL_TANK_DX} m, 10 s")
    axes[1].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.savefig(OUT / "validation_still_tank.png", dpi=DPI)
    plt.close(fig)


def observed_order(coarse: float, mid: float, fine: float) -> tuple[float, float]:
    """Observed order ``p = log2(|f_2h − f_h| / |f_h − f_h/2|)`` of three values on grids
    halved each time, and the Richardson estimate ``f_h/2 + (f_h/2 − f_h) / (2^p − 1)``.

    NaN where the differences change sign (no monotone convergence to measure); no estimate
    where they grow (p ≤ 0: not in the asymptotic range)."""
    d1, d2 = mid - coarse, fine - mid
    if d1 == 0 or d2 == 0 or (d1 > 0) != (d2 > 0):
        return math.nan, math.nan
    p = math.log2(abs(d1) / abs(d2))
    return p, (fine + d2 / (2**p - 1)) if p > 0 else math.nan


def drop_convergence(case: str) -> None:
    names = ("H_c_plus", "D_c_crater_plus", "H_d_plus", "H_s_plus")
    fig, axes = plt.subplots(1, 4, figsize=(13, 3.2), layout="constrained")
    print(f"\n## {case}: maxima and their times")
    print("| dx | d/dx | max H_c⁺ | t | max D_c⁺ (crater) | t | max H_d⁺ | t | max H_s⁺ | t |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    maxima: dict[str, list[float]] = {n: [] for n in names}
    for dx, colour in zip(DROP_DX, COLOURS, strict=True):
        m = rsph.impact_metrics(run_case(case, dx))
        for ax, name in zip(axes, names, strict=True):
            ax.plot(m["t"], m[name], color=colour, lw=1.1, label=f"dx = {dx} m")
            ax.set(xlabel="t [s]", title=name.replace("_plus", "⁺").replace("_crater", " (crater)"))
            ax.grid(alpha=0.3)
        row = [f"{dx}", f"{0.2 / dx:.0f}"]
        for name in names:
            i = m[name].arg_max()
            maxima[name].append(float(m[name][i]))
            row += [f"{m[name][i]:.3f}", f"{m['t'][i]:.2f}"]
        print("| " + " | ".join(row) + " |")
    print("\n| metric | observed order p | Richardson estimate |")
    print("|---|---|---|")
    for name in names:
        p, extrapolated = observed_order(*maxima[name])
        print(f"| max {name} | {p:.2f} | {extrapolated:.3f} |")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{case}: convergence of the impact metrics (d/dx = 10, 20, 40)")
    fig.savefig(OUT / f"validation_{case}_convergence.png", dpi=DPI)
    plt.close(fig)


def single_drop() -> None:
    drop_convergence("single")


def vertical_drops() -> None:
    drop_convergence("vertical")


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    steps = ["dam_break", "martin_moyce", "still_tank", "single_drop", "vertical_drops"]
    for step in sys.argv[1:] or steps:
        globals()[step]()
