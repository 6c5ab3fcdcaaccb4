"""Martin & Moyce (1952) column collapse: surge front Z(T) and residual height H(τ).

Case ``martin-moyce``: column a = 0.5 m wide, 2a high, dry tank 6a long, c0 = 10 sqrt(2 g 2a).
The flow is inviscid and scales with a, so Z = x/a against T = t sqrt(2g/a) is compared with
the a = 2.25 in experiment directly. CI runs a/dx = 20 (dx = 0.025 m, ~15 s), to t = 1 s
(T ≈ 6.3, τ ≈ 4.4); ``RSPH_VALIDATION_FULL=1`` adds a/dx = 40.

The experiment's front lags every inviscid computation (the gate takes time to lift, the bed
has friction, the front is three-dimensional); the published SPH and VOF results lead it by
5–15 %. So the front is tested on its *speed* in the second half of the record (a lag is a
time shift and drops out) and on a one-sided bound of its lead; the residual height, set by
the column's own drainage, is compared directly.
"""

from __future__ import annotations

import numpy as np
import pytest
from _validation import MM_A, collapse_history, full, reference, run_case

pytestmark = [pytest.mark.slow, pytest.mark.validation]

RESOLUTIONS = [20, 40] if full() else [20]
FRONTS = {
    "ocellaris_martin_moyce_front.csv": ("T", "Z"),
    "pysph_martin_moyce_n2_2_a2.25in.csv": ("T", "Z"),
    "openmps_martin_moyce_1952_a2.25in.csv": ("t", "z"),
}
T_LAST = 3.4  # last measured front point (T = 3.33); the far wall is at Z = 6


def _history(n):
    return collapse_history(run_case("martin-moyce", MM_A / n, 1.0))


@pytest.mark.parametrize("n", RESOLUTIONS)
@pytest.mark.parametrize("name", sorted(FRONTS))
def test_surge_front_speed_and_lead(n, name):
    h = _history(n)
    tc, zc = FRONTS[name]
    ref = reference(name)
    t_ref, z_ref = ref[tc].to_numpy(), ref[zc].to_numpy()
    keep = t_ref <= T_LAST
    ours = np.interp(t_ref[keep], h["T"].to_numpy(), h["Z"].to_numpy())
    lead = ours / z_ref[keep] - 1.0
    # Measured at a/dx = 20: mean lead +8.4 % to +10.8 % over the three digitisations, at most
    # +14 %. Behind the experiment (< 0) or more than 20 % ahead would be wrong physics.
    assert lead.mean() > 0.0, lead
    assert lead.max() < 0.20, lead
    # Front speed dZ/dT for T in [1.5, 3.4] (least squares): measured 1.37–1.45 against
    # 1.34–1.37 for the data (+0.5 % to +6 %). Shallow-water theory's 2.0 is the upper limit
    # of an ideal dry-bed surge; ±10 % of the measured slope is the data's own spread.
    late = (t_ref[keep] >= 1.5) & (t_ref[keep] <= T_LAST)
    slope_ours = np.polyfit(t_ref[keep][late], ours[late], 1)[0]
    slope_ref = np.polyfit(t_ref[keep][late], z_ref[keep][late], 1)[0]
    assert abs(slope_ours / slope_ref - 1.0) < 0.10, (slope_ours, slope_ref)


@pytest.mark.parametrize("n", RESOLUTIONS)
def test_residual_height_at_the_back_wall(n):
    h = _history(n)
    ref = reference("ocellaris_martin_moyce_residual_height.csv")
    tau_ref, h_ref = ref["tau"].to_numpy(), ref["H"].to_numpy()
    keep = tau_ref <= float(h["tau"].max())
    ours = np.interp(tau_ref[keep], h["tau"].to_numpy(), h["H_res"].to_numpy())
    diff = ours - h_ref[keep]
    # Measured at a/dx = 20, τ ≤ 4.4 (13 points): RMS 0.012, largest 0.021 of the initial
    # height 2a — under one particle row (dx / 2a = 0.025). Bounds: RMS 0.02, peak 0.035
    # (1.4 rows, the top-particle quantisation plus the data's digitisation).
    assert np.sqrt(np.mean(diff**2)) < 0.02, diff
    assert np.abs(diff).max() < 0.035, diff
