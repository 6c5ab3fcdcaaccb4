"""Sensitivity of the single-drop metrics to the unstated or chosen parameters (issue 5).

One ``single`` run per variant at ``DX`` (parameters at the top), each changing one field of
the scenario from its default; prints a Markdown table of the maxima (and their times) for
``docs/validation.md``. On demand only (~1 min per variant at dx = 0.02 on two cores)::

    RSPH_VALIDATION_DIR=/tmp/val nice -n 10 python tests/validation/sensitivity.py
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import polars as pl

import rsph

DX = 0.02
THREADS = 2
VARIANTS: dict[str, dict[str, object]] = {
    "default (δ 0.1, α 0.02, h/dx 2, c0 = 10 sqrt(gH) = 31.3 m/s, β 100/s)": {},
    "δ = 0.05": {"delta": 0.05},
    "δ = 0.2": {"delta": 0.2},
    "α = 0.01": {"alpha": 0.01},
    "α = 0.05": {"alpha": 0.05},
    "c0 × 1.5 (impact Mach 0.089 → 0.060)": {"c0_factor": 1.5},
    "h/dx = 1.5": {"h_factor": 1.5},
    "no damping zones": {"damping_walls": ()},
}


def variant_scenario(changes: dict[str, object]) -> rsph.scenarios.Scenario:
    changes = dict(changes)
    factor = changes.pop("c0_factor", None)
    sc = rsph.scenarios.get("single", dx=DX, **changes)
    if factor is not None:
        sc = sc.replace(c0=float(factor) * sc.sound_speed)
    return sc


def measure_run(run_dir: Path) -> dict[str, float]:
    m = rsph.impact_metrics(run_dir)
    level = json.loads((run_dir / "meta.json").read_text())["analysis"]["surface_level"]
    out: dict[str, float] = {}
    for name in ("H_c_plus", "D_c_crater_plus", "H_d_plus"):
        i = m[name].arg_max()
        out[name], out[f"t_{name}"] = float(m[name][i]), float(m["t"][i])
    at = m.filter(pl.col("t") >= 0.88 - 1e-9).sort("t")
    out["top_0.88"] = level + float(at["H_s_all"][0]) if at.height else float("nan")
    return out


def main(root: Path) -> None:
    print("| variant | max H_c⁺ (t) | max D_c⁺ crater | max H_d⁺ (t) | column top at 0.88 s [m] |")
    print("|---|---|---|---|---|")
    for k, (label, changes) in enumerate(VARIANTS.items()):
        run_dir = root / f"single-sensitivity-{k}"
        meta = run_dir / "meta.json"
        if not (meta.exists() and json.loads(meta.read_text())["status"] == "finished"):
            rsph.run(
                variant_scenario(changes),
                run_dir,
                threads=THREADS,
                resume=True,
                progress=False,
                figures=False,
            )
        r = measure_run(run_dir)
        print(
            f"| {label} | {r['H_c_plus']:.3f} ({r['t_H_c_plus']:.2f}) | "
            f"{r['D_c_crater_plus']:.3f} | {r['H_d_plus']:.3f} ({r['t_H_d_plus']:.2f}) | "
            f"{r['top_0.88']:.2f} |",
            flush=True,
        )


if __name__ == "__main__":
    main(Path(os.environ.get("RSPH_VALIDATION_DIR", "/tmp/rsph-sensitivity")))
    sys.exit(0)
