"""Dam break (Buchner 2002; Marrone et al. 2011): front and far-wall pressures.

Case ``dam-break``: column H = 0.6 m x 2H in a 5.366 H tank, no damping, c0 = 10 sqrt(2gH).
CI runs H/dx = 20 (dx = 0.03 m, ~20 s); ``RSPH_VALIDATION_FULL=1`` adds H/dx = 40 and 80
(the references' resolutions; 2.5 and 12.5 minutes on two cores). Pressures are p/(ρ0 g H)
against T = t sqrt(g/H), smoothed by a 0.1-wide running mean (≈ 25 ms): a point sensor in
weakly compressible SPH rings at the acoustic period, and the experiment's sensor integrates
over its 8.4 mm face.

Tolerances are per resolution (measured values in the comments and in
``tests/validation/README.md``); the early run-up phase at 0.16 m, where rsph disagrees
with Marrone's δ-SPH and Buchner's experiment, is documented in ``docs/validation.md`` and
not asserted.
"""

from __future__ import annotations

import numpy as np
import pytest
from _validation import (
    DB_H,
    curve_error,
    full,
    impact_time,
    moving_average,
    reference,
    run_case,
    snapshots,
    wall_pressure,
)

pytestmark = [pytest.mark.slow, pytest.mark.validation]

SMOOTH = 0.1
P1_Y, P2_Y = 0.160, 0.584  # Buchner's P1, P2 (Marrone's files); 0.160 is also De Courcy's P4

# Tolerances per H/dx: (front RMS / H, 0.16 m sensor RMS over T in [2, 7.5]), both against the
# TrixiParticles run at the nearest resolution it has (H/dx = 40 for 20 and 40, 80 for 80).
TOL = {20: (0.15, 0.16), 40: (0.03, 0.10), 80: (0.02, 0.08)}
RESOLUTIONS = [20, 40, 80] if full() else [20]


def _trixi(n):
    return reference(f"trixi_wcsph_deltasph_H{80 if n >= 80 else 40}.csv")


def _run(n):
    return run_case("dam-break", DB_H / n)


def _smoothed(run_dir, y):
    t, p = wall_pressure(run_dir, y)
    return t, moving_average(t, p, SMOOTH)


@pytest.mark.parametrize("n", RESOLUTIONS)
def test_front_follows_the_reference_wcsph_run(n):
    """Max fluid x before the far-wall impact against TrixiParticles' δ-SPH.

    Same definition as the reference (largest particle-centre x). Measured RMS 0.108 H at
    H/dx = 20 (the coarse front lags, by up to 0.18 H at t = 0.6 s), 0.018 H at H/dx = 40 and
    0.012 H at H/dx = 80 (against Trixi's H/dx = 80 run).
    """
    frames = snapshots(_run(n))
    t = np.array([f["t"][0] for f in frames])
    x = np.array([f["x"].max() for f in frames])
    ref = _trixi(n)
    keep = t <= 0.6  # impact on the far wall at t ≈ 0.61 s
    expected = np.interp(t[keep], ref["time"].to_numpy(), ref["max_x"].to_numpy())
    rms = float(np.sqrt(np.mean((x[keep] - expected) ** 2)) / DB_H)
    assert rms < TOL[n][0], rms


@pytest.mark.parametrize("n", RESOLUTIONS)
def test_pressure_at_0_16m_against_the_reference_wcsph_run(n):
    """The 0.16 m sensor against TrixiParticles' P4 (same height, same scheme family).

    Both smoothed alike, pressure clipped at zero as in the reference, T in [2, 7.5] (impact,
    run-up, reflected wave). Measured RMS 0.125 (H/dx = 20), 0.078 (40) and 0.059 (80, against
    Trixi's H/dx = 80) of ρ0 g H.
    """
    t, p = wall_pressure(_run(n), P1_Y)
    ours = moving_average(t, np.maximum(p, 0.0), SMOOTH)
    ref = _trixi(n)
    t_ref = ref["time"].to_numpy() * np.sqrt(9.81 / DB_H)
    p_ref = moving_average(t_ref, ref["P4"].to_numpy() / (1000 * 9.81 * DB_H), SMOOTH)
    err = curve_error(t, ours, t_ref, p_ref, (2.0, 7.5))
    assert err.rms < TOL[n][1], err


@pytest.mark.parametrize("n", RESOLUTIONS)
def test_quasi_static_phase_against_experiment_and_delta_sph(n):
    """T in [4.5, 5.8] at P1 and [4.0, 6.0] at P2: the pile of water on the wall.

    Measured RMS at P1: 0.05 vs Marrone H/dx = 80 at all three resolutions, 0.08 / 0.11 / 0.12
    vs Buchner; at P2 0.05 / 0.05 / 0.03 vs Marrone and 0.08 vs Buchner. Against the
    experiment the bound is wider: it scatters, and its late part is three-dimensional.
    """
    run_dir = _run(n)
    for y, name, window in ((P1_Y, "P1", (4.5, 5.8)), (P2_Y, "P2", (4.0, 6.0))):
        t, p = _smoothed(run_dir, y)
        marrone = reference(f"trixi_marrone2011_sim_{name}.csv")
        buchner = reference(f"trixi_buchner2002_exp_{name}.csv")
        vs_sim = curve_error(t, p, marrone["time"].to_numpy(), marrone["h80"].to_numpy(), window)
        vs_exp = curve_error(t, p, buchner["time"].to_numpy(), buchner[name].to_numpy(), window)
        assert vs_sim.rms < 0.08, (name, vs_sim)
        assert vs_exp.rms < 0.15, (name, vs_exp)


@pytest.mark.parametrize("n", RESOLUTIONS)
def test_second_impact_and_p2_arrival_times(n):
    """Timing: the reflected wave's impact at P1 and the arrival of water at P2.

    Second P1 peak (T in [5.8, 7.3]): measured T = 6.33 / 6.47 / 6.46 (H/dx = 20 / 40 / 80)
    against Marrone 6.31 (H/dx = 40) – 6.37 (80); the experiment peaks earlier, at 5.83, as in
    Marrone's own runs. P2 arrival (smoothed p > 0.1, after the acoustic ringing, T > 3.5):
    measured 4.91 / 4.81 / 4.76, Buchner 4.87, Marrone 4.71 – 4.74. Bounds: 0.15 in T (3 %).
    """
    run_dir = _run(n)
    t, p = _smoothed(run_dir, P1_Y)
    late = (t >= 5.8) & (t <= 7.3)
    t_peak = float(t[late][np.argmax(p[late])])
    marrone = reference("trixi_marrone2011_sim_P1.csv")
    mt = marrone["time"].to_numpy()
    ml = (mt >= 5.8) & (mt <= 7.3)
    t_ref = float(mt[ml][np.argmax(marrone["h80"].to_numpy()[ml])])
    assert abs(t_peak - t_ref) < 0.15, (t_peak, t_ref)

    t2, p2 = _smoothed(run_dir, P2_Y)
    after = t2 > 3.5
    arrival = impact_time(t2[after], p2[after])
    buchner = reference("trixi_buchner2002_exp_P2.csv")
    t_exp = impact_time(buchner["time"].to_numpy(), buchner["P2"].to_numpy())
    assert abs(arrival - t_exp) < 0.15, (arrival, t_exp)
