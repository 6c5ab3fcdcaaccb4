"""Drop impact with and without particle shifting at several resolutions (issue 13): do the
jet height H_s⁺ and the crown height H_d⁺ converge with dx when the particles are shifted?

Reads run folders in the layout of ``rsph reproduce`` (``ROOT/cases/single``,
``ROOT/sweep-horizontal/s_l_*``), one root per resolution and variant, so a reproduce run, a
``rsph reproduce --set shifting=sun2017`` run, or ``rsph run single --out ROOT/cases/single``
plus ``rsph sweep horizontal --out ROOT/sweep-horizontal`` all serve. For ``single`` and each
horizontal-sweep case: the maximum over the run of H_c⁺, D_c⁺ (crater phase), H_s⁺, H_d⁺
(docs/method.md §5) per dx and variant, and for three resolutions refined by 2 the observed
order ``p = log2(|f(4dx) − f(2dx)| / |f(2dx) − f(dx)|)`` with the Richardson-extrapolated
value; where the differences do not shrink (ratio ≤ 1 or changing sign) the table says
"no convergence" instead of an order.

Run on demand (not collected by pytest)::

    cd tests/validation && python shifting_convergence.py \\
        --runs none:0.02=R02,none:0.01=R01,none:0.005=R005,sun2017:0.02=S02,...

The tables go into docs/validation.md.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import polars as pl

import rsph
from rsph.sweep import summarize

METRICS = ("H_c_plus", "D_c_crater_plus", "H_s_plus", "H_d_plus")


def case_folders(root: Path) -> dict[str, Path]:
    """The finished run folders under a reproduce-layout root: ``single`` and the horizontal
    sweep's cases, by name."""
    found: dict[str, Path] = {}
    single = root / "cases" / "single"
    if (single / "meta.json").exists():
        found["single"] = single
    for case in sorted((root / "sweep-horizontal").glob("s_l_*")):
        if (case / "meta.json").exists():
            found[f"horizontal {case.name}"] = case
    return found


def maxima(folder: Path) -> dict[str, float]:
    m = rsph.impact_metrics(folder)
    m = m.with_columns(
        pl.lit("x").alias("family"), pl.lit(0.0).alias("value"), pl.lit(0.0).alias("dx")
    )
    row = summarize(m).row(0, named=True)
    return {k: float(row[f"{k}_max"]) for k in METRICS}


def order(coarse: float, mid: float, fine: float) -> str:
    """Observed order and extrapolated value of three values at dx ratio 2, or why not."""
    d1, d2 = coarse - mid, mid - fine
    if d2 == 0.0 or d1 == 0.0 or d1 * d2 < 0.0 or abs(d1) <= abs(d2):
        return "no convergence"
    p = math.log2(abs(d1) / abs(d2))
    extrapolated = fine - d2 / (2.0**p - 1.0)
    return f"p = {p:.2f} (→ {extrapolated:.3f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--runs",
        required=True,
        help="comma-separated VARIANT:DX=ROOT (reproduce-layout folders)",
    )
    args = ap.parse_args()
    roots: dict[tuple[str, float], Path] = {}
    for item in args.runs.split(","):
        key, _, root = item.partition("=")
        variant, _, dx = key.partition(":")
        roots[(variant, float(dx))] = Path(root)
    table: dict[tuple[str, str, float], dict[str, float]] = {}
    for (variant, dx), root in roots.items():
        for case, folder in case_folders(root).items():
            table[(case, variant, dx)] = maxima(folder)
    cases = sorted({c for c, _, _ in table}, key=lambda c: (c != "single", c))
    variants = sorted({v for _, v, _ in table})
    for name in METRICS:
        print(f"\n### max {name}\n")
        dxs = sorted({dx for _, _, dx in table}, reverse=True)
        head = " | ".join(f"dx = {dx:g}" for dx in dxs)
        print(f"| case | shifting | {head} | observed order |")
        print("|---|---|" + "---|" * len(dxs) + "---|")
        for case in cases:
            for variant in variants:
                vals = [table.get((case, variant, dx), {}).get(name) for dx in dxs]
                cells = " | ".join("–" if v is None else f"{v:.3f}" for v in vals)
                known = [v for v in vals if v is not None]
                conv = order(*known[:3]) if len(known) == 3 and len(dxs) == 3 else "–"
                print(f"| {case} | {variant} | {cells} | {conv} |")


if __name__ == "__main__":
    main()
