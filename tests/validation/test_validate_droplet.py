"""Droplet impact: mirror symmetry at the gauge, and single-drop metrics against a finer run.

``single-gauge`` (d = 0.3 m from (1.0, 1.7), gauge at (1.0, 0.5)) at dx = 0.02 m: the lattice
and the solver are mirror-symmetric about x = 1 and neighbour sums run in particle-id order,
so the gauge's u_x is round-off. ``single`` at dx = 0.02 m against the maxima measured once at
dx = 0.01 m (``RSPH_VALIDATION_FULL=1`` runs that finer case too and checks the two against
each other live, and checks dx = 0.01 against the maxima measured once at dx = 0.005, the paper
grade: 28 min on two cores, too long to run in the tier).
"""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest
from _validation import full, run_case

import rsph

pytestmark = [pytest.mark.slow, pytest.mark.validation]

#: Maxima of the single-drop metrics at dx = 0.01 m (run once, 300 s; docs/validation.md) and
#: the time of the maximum [s].
FINE = {"H_c_plus": (0.749, 0.58), "D_c_crater_plus": (2.990, 0.58)}
#: Relative bound of the dx = 0.02 maximum against the dx = 0.01 one. Measured: H_c⁺ 0.676
#: (−9.8 %), D_c⁺ 2.891 (−3.3 %). The crater floor is a few particle rows deep at dx = 0.02
#: (d/dx = 10), so its depth converges from below at first order in dx — the bound is ~1.5x
#: the measured gap; a change of scheme or metric that moves the crater by a drop radius
#: breaks it. (H_d⁺ is not compared: it falls 16 % from dx = 0.02 to 0.01, 1.00 → 0.84, and
#: two resolutions do not show whether it has converged.)
BOUND = {"H_c_plus": 0.15, "D_c_crater_plus": 0.08}
#: Maxima at dx = 0.005 m (run once, 1672 s on two cores; docs/validation.md): the crater
#: converges (observed order 2.8 for H_c⁺ from the three resolutions), so dx = 0.01 sits
#: within 1.5 % (H_c⁺ 0.749) and 0.1 % (D_c⁺ 2.990) of it.
FINEST = {"H_c_plus": (0.760, 0.58), "D_c_crater_plus": (2.993, 0.58)}
#: Relative bound of dx = 0.01 against dx = 0.005: twice the gap the observed order predicts
#: from the 0.02 -> 0.01 change (10 % / 2^2.8 ≈ 1.5 % for H_c⁺; D_c⁺ converged faster), so
#: a change that moves the converged crater by a few percent fails.
BOUND_FINEST = {"H_c_plus": 0.03, "D_c_crater_plus": 0.02}


def test_gauge_ux_is_round_off():
    run_dir = run_case("single-gauge", 0.02)
    probes = pl.read_parquet(run_dir / "probes.parquet")
    u = np.abs(np.nan_to_num(probes["u"].to_numpy()))
    v = np.abs(np.nan_to_num(probes["v"].to_numpy()))
    # Measured: max |u_x| = 3.5e-13 m/s against max |u_y| = 0.30 m/s (ratio 1e-12). Any
    # asymmetric term (a one-sided wall, a storage-order dependence) gives 1e-3 or more.
    assert v.max() > 0.1  # the impact's pressure wave and flow did reach the gauge
    assert u.max() < 1e-8 * v.max(), (u.max(), v.max())


def _maxima(dx):
    m = rsph.impact_metrics(run_case("single", dx))
    out = {}
    for name in FINE:
        i = m[name].arg_max()
        out[name] = (float(m[name][i]), float(m["t"][i]))
    return out


def test_single_drop_crater_is_near_the_finer_run():
    coarse = _maxima(0.02)
    fine = _maxima(0.01) if full() else FINE
    for name, (value, t) in coarse.items():
        ref, t_ref = fine[name]
        assert abs(value / ref - 1.0) < BOUND[name], (name, value, ref)
        # the time of deepest crater: within two snapshot intervals (0.02 s each)
        assert abs(t - t_ref) <= 0.04 + 1e-9, (name, t, t_ref)


@pytest.mark.skipif(not full(), reason="dx = 0.01 runs in the full tier (RSPH_VALIDATION_FULL=1)")
def test_single_drop_crater_at_dx_001_is_near_the_paper_grade_run():
    for name, (value, t) in _maxima(0.01).items():
        ref, t_ref = FINEST[name]
        assert abs(value / ref - 1.0) < BOUND_FINEST[name], (name, value, ref)
        assert abs(t - t_ref) <= 0.02 + 1e-9, (name, t, t_ref)
