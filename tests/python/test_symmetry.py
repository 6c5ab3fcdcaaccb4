"""Symmetry planes through the Python layers (docs/method.md §15): a half-domain `single` run
equals the full-domain run particle by particle and on every impact metric (measured on the
mirrored snapshots), the scenario keeps only the simulated side, meta.json records the planes,
probes beyond a plane read the mirror point, and refusals name the parameter."""

from __future__ import annotations

import json

import numpy as np
import polars as pl
import pytest

import rsph
from rsph import scenarios
from rsph.metrics import impact_metrics, mirrored
from rsph.run import run

DX = 0.02
T_END = 0.5  # the drop (at rest from y = 1.5) hits the pool at about 0.29 s


def _single(**kw: object) -> scenarios.Scenario:
    return scenarios.get("single", dx=DX, t_end=T_END, output_every=0.04, **kw)


def test_half_domain_single_equals_the_full_domain_on_particles_and_metrics(tmp_path):
    full_sc = _single()
    half_sc = _single(symmetry_x=1.0)
    full = run(full_sc, tmp_path / "full", threads=2, progress=False, figures=False, vtk=False)
    half = run(half_sc, tmp_path / "half", threads=2, progress=False, figures=False, vtk=False)
    meta = json.loads((tmp_path / "half" / "meta.json").read_text())
    assert meta["analysis"]["symmetry"] == [{"axis": "x", "at": 1.0}]
    assert meta["parameters"]["symmetry_x"] == 1.0
    assert (
        meta["n_fluid"] * 2 == json.loads((tmp_path / "full" / "meta.json").read_text())["n_fluid"]
    )
    # the same damping zones for the metrics: the full domain's
    assert (
        meta["analysis"]["damping"]
        == json.loads((tmp_path / "full" / "meta.json").read_text())["analysis"]["damping"]
    )
    # Particle by particle (the half run's particles are the full run's with x < 1, in the same
    # order): round-off apart (docs/validation.md "Symmetry planes": 1e-14 m at dx = 0.04).
    snaps = (tmp_path / "full" / "snapshots").glob("*.parquet")
    last = sorted(q for q in snaps if q.stem.isdigit())[-1].name
    f = pl.read_parquet(tmp_path / "full" / "snapshots" / last)
    h = pl.read_parquet(tmp_path / "half" / "snapshots" / last)
    x0 = full_sc.fluid_particles()[0][:, 0]
    kept = np.flatnonzero(x0 < 1.0)
    assert len(kept) == h.height
    fx, fy = f["x"].to_numpy()[kept], f["y"].to_numpy()[kept]
    fu = f["u"].to_numpy()[kept]
    past = fx > 1.0  # a full-run particle past the axis stands for its mirror twin
    fx, fu = np.where(past, 2.0 - fx, fx), np.where(past, -fu, fu)
    assert np.abs(h["x"].to_numpy() - fx).max() < 1e-11
    assert np.abs(h["y"].to_numpy() - fy).max() < 1e-11
    assert np.abs(h["u"].to_numpy() - fu).max() < 1e-10
    assert (h["x"].to_numpy() <= 1.0).all()
    # Every impact metric: measured on the mirrored half-domain snapshots, equal to the full run
    # (to the same round-off: the metrics are functions of the positions).
    mf, mh = impact_metrics(full), impact_metrics(half)
    assert mf.height == mh.height > 5
    for col in ("H_c", "D_c", "H_s", "H_s_all", "H_d_frame", "H_d", "n_fragments"):
        a, b = mf[col].to_numpy().astype(float), mh[col].to_numpy().astype(float)
        assert np.array_equal(np.isnan(a), np.isnan(b)), col
        ok = ~np.isnan(a)
        assert np.allclose(a[ok], b[ok], rtol=0.0, atol=1e-9), (col, a, b)
    assert np.nanmax(mf["H_c"].to_numpy().astype(float)) > 0.05  # the crater has opened
    # energies scaled to the full domain
    assert np.allclose(mh["kinetic"].to_numpy(), mf["kinetic"].to_numpy(), rtol=1e-9, atol=1e-9)
    # Probing the snapshots after the run (`rsph probe`): the half run is probed mirrored, so a
    # point on the plane, one within a support of it and one beyond it read what the full run
    # reads (the point beyond once read the empty side: NaN). Tolerance: the pressure is
    # c0^2 (rho - rho0) from sums of the same particles in another order and of positions equal
    # to 1e-11 m, so it agrees to round-off times c0^2 (c0 ~ 50 m/s here).
    pts = [(1.0, 0.8), (0.97, 0.95), (1.05, 0.9), (0.6, 0.5)]
    pf, ph = rsph.probe_run(full, pts), rsph.probe_run(half, pts)
    assert pf.height == ph.height == 4 * mf.height
    for col in ("u", "v", "p"):
        a, b = pf[col].to_numpy(), ph[col].to_numpy()
        assert np.array_equal(np.isnan(a), np.isnan(b)), col
        assert not np.isnan(a).all()
        ok = ~np.isnan(a)
        tol = 1e-6 if col == "p" else 1e-9
        assert np.allclose(a[ok], b[ok], rtol=0.0, atol=tol), (col, np.abs(a[ok] - b[ok]).max())
    # on the plane u = 0 by symmetry: the mirror images cancel it to round-off
    on_plane = ph.filter(pl.col("probe") == 0)["u"].to_numpy()
    assert np.nanmax(np.abs(on_plane)) < 1e-9


def test_mirrored_frame_reflects_positions_and_normal_velocity():
    frame = pl.DataFrame(
        {"id": [0, 1], "x": [0.9, 0.5], "y": [0.1, 0.2], "z": [0.3, 0.95], "u": [1.0, 2.0]}
    )
    out = mirrored(frame, [{"axis": "x", "at": 1.0}, {"axis": "z", "at": 1.0}])
    assert out.height == 8 and out["id"].n_unique() == 8
    assert sorted(out["x"].round(12).to_list()) == [0.5, 0.5, 0.9, 0.9, 1.1, 1.1, 1.5, 1.5]
    img = out.filter(pl.col("id") == 2)
    assert img["x"][0] == pytest.approx(1.1) and img["u"][0] == -1.0


def test_scenario_keeps_the_simulated_side_and_refuses_planes_that_are_no_symmetry():
    full, half = _single(), _single(symmetry_x=1.0)
    assert len(half.fluid_particles()[0]) * 2 == len(full.fluid_particles()[0])
    assert len(half.wall_particles()) * 2 == len(full.wall_particles())
    assert (half.fluid_particles()[0][:, 0] < 1.0).all()
    assert half.domain[2] == 1.0 and [z.wall for z in half.damping] == ["left", "bottom"]
    sim = half.build(threads=1)
    assert sim.params["symmetry_x"] == 1.0
    # a probe beyond the plane reads its mirror point, the velocity mirrored back
    sim.step(5)
    u, p = sim.probe([(0.9, 0.8), (1.1, 0.8)])
    # (2 - 1.1 is 0.9 to one rounding, so the values agree to round-off, not bitwise)
    assert p[0] > 0.0 and p[1] == pytest.approx(p[0], rel=1e-12)
    assert u[1] == pytest.approx(u[0] * np.array([-1.0, 1.0]), rel=1e-9, abs=1e-12)
    for bad, message in [
        (dict(symmetry_x=0.8), "symmetry_x: got 0.8 m; a symmetry plane must be the tank's"),
        (dict(symmetry_y=0.5), "symmetry_y: got 0.5; a scenario's symmetry planes are vertical"),
        (dict(symmetry_z=1.0), "symmetry_z: got 1, but the particles are 2D"),
    ]:
        with pytest.raises(rsph.ConfigError, match=message.replace("(", r"\(")):
            _single(**bad).build(threads=1)
    lone = scenarios.get("horizontal", dx=DX).replace(
        drops=(scenarios.Drop((0.75, 1.5), 0.2),), symmetry_x=1.0
    )
    with pytest.raises(rsph.ConfigError, match=r"drop 0 .* has no mirror twin"):
        lone.validate()


def test_3d_paper_cases_are_quarter_domains_unless_full_domain():
    sc = scenarios.get("single", dim=3)
    assert sc.symmetry_planes == ((0, 1.0), (2, 1.0))
    full = sc.replace(symmetry_x=None, symmetry_z=None)
    n_q, n_f = len(sc.fluid_particles()[0]), len(full.fluid_particles()[0])
    assert n_f == 4 * n_q
    from rsph.cli import _parser, _scenario

    args = _parser().parse_args(["show", "single", "--dim", "3", "--full-domain"])
    assert _scenario(args, "rsph show")[0].symmetry_planes == ()
