"""The one parameter schema (declared in ``rust/params.rs``): what Python reads from it, the
role selectors from Python through Rust into ``meta.json``, validation done by the solver for
``Simulation``, ``Scenario`` and the CLI alike, and the one wall-face distance."""

from __future__ import annotations

import json
import pickle
import re

import numpy as np
import pytest
from conftest import hydrostatic, lattice_tank

import rsph
from rsph.cli import main
from rsph.scenarios import Scenario, get
from rsph.scenarios._model import SOLVER_FIELDS

SCHEMA = {p["name"]: p for p in rsph.parameter_schema()}
SELECTORS = {n: p for n, p in SCHEMA.items() if p["choices"]}
NOT_YET = "is not implemented yet"


def test_schema_rows_are_complete_and_defaults_are_the_solvers():
    assert set(SELECTORS) == {
        "wall_slip",
        "kernel",
        "density_diffusion",
        "viscosity",
        "wall_model",
        "integrator",
        "shifting",
        "multiply_add",
    }
    want = {
        "kernel": "wendland_c2",
        "density_diffusion": "antuono",
        "viscosity": "artificial",
        "wall_model": "adami",
        "integrator": "rk4",
        "shifting": "none",
        "multiply_add": "separate",
        "mu": 1e-3,
        "cfl": None,
        "cfl_force": None,
    }
    for name, default in want.items():
        assert SCHEMA[name]["default"] == default, name
    for p in SCHEMA.values():
        assert set(p) == {"name", "type", "default", "unit", "allowed", "choices", "group", "doc"}
        assert p["doc"] and p["group"] in ("physics", "speed"), p["name"]
    assert SCHEMA["mu"]["unit"] == "Pa·s" and SCHEMA["h_factor"]["allowed"] == "[1, 4]"
    # Scenario, Simulation and SolverParams take their defaults from the schema
    sc = Scenario()
    for name in SOLVER_FIELDS:
        assert getattr(sc, name) == SCHEMA[name]["default"], name
    assert sc.dx == SCHEMA["dx"]["default"]
    fluid, walls = lattice_tank(0.4, 0.2, 0.02)
    sim = rsph.Simulation(fluid, walls, dx=0.02, threads=1)
    for name, p in SCHEMA.items():
        if name not in ("dx", "threads", "domain"):  # the domain and threads in use
            assert sim.params[name] == p["default"], name
    # the docs of Simulation and Scenario are the schema's
    for name in SCHEMA:
        assert f"{name}: " in (rsph.Simulation.__doc__ or ""), name
    for name in SOLVER_FIELDS:
        assert f"{name}: {SCHEMA[name]['doc'].rstrip('.')}" in (Scenario.__doc__ or ""), name


def test_solver_params_round_trip_and_refuse_bad_values():
    p = rsph.SolverParams(alpha=0.05, kernel="wendland_c4", gravity=np.array([0.0, -1.0]))
    assert p.alpha == 0.05 and p.kernel == "wendland_c4" and p.gravity == (0.0, -1.0)
    assert p.replace(alpha=0.1).alpha == 0.1 and p.alpha == 0.05
    assert p.to_dict()["kernel"] == "wendland_c4" and list(p.to_dict()) == list(SCHEMA)
    assert p == rsph.SolverParams(**p.to_dict())
    assert pickle.loads(pickle.dumps(p)) == p  # dask and process pools carry it
    assert eval(repr(p), {"SolverParams": rsph.SolverParams}) == p
    with pytest.raises(rsph.ConfigError, match=r"^foo: unknown solver parameter; known: dx, c0,"):
        rsph.SolverParams(foo=1)
    with pytest.raises(AttributeError):
        _ = p.nope


@pytest.mark.parametrize("name", sorted(SELECTORS))
def test_each_selector_value_goes_from_python_to_rust_and_back(name):
    fluid, walls = lattice_tank(0.4, 0.2, 0.02)
    for choice in SELECTORS[name]["choices"]:
        assert getattr(rsph.SolverParams(**{name: choice}), name) == choice
        try:
            sim = rsph.Simulation(
                fluid,
                walls,
                dx=0.02,
                c0=20.0,
                fluid_pressure=hydrostatic(fluid, 0.2),
                threads=1,
                **{name: choice},
            )
        except rsph.ConfigError as err:
            # a variant whose physics has not landed is refused up front, by name
            assert str(err) == (
                f"{name}: '{choice}' {NOT_YET}; implemented: "
                + re.search(r"implemented: (.*)$", str(err)).group(1)
            )
            assert choice != SELECTORS[name]["default"]
            continue
        assert sim.params[name] == choice
        assert sim.solver_params.to_dict()[name] == choice
    # a bad value: the parameter, the value and every allowed value
    allowed = SELECTORS[name]["allowed"]
    with pytest.raises(rsph.ConfigError) as err:
        rsph.Simulation(fluid, walls, dx=0.02, **{name: "bogus"})
    assert str(err.value) == f"{name}: got 'bogus'; allowed values are {allowed}"
    with pytest.raises(rsph.ConfigError) as err:
        get("single", **{name: "bogus"}).validate()
    assert str(err.value) == f"{name}: got 'bogus'; allowed values are {allowed}"


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"h_factor": 5}, "h_factor: got 5; allowed range is [1, 4]"),
        (
            {"wall_slip": "noslip"},
            "wall_slip: got 'noslip'; allowed values are 'free' and 'no-slip'",
        ),
        ({"alpha": "big"}, "alpha: got 'big'; must be a real number"),
        ({"mu": 0.0}, "mu: got 0; must be a finite number > 0"),
        ({"c0": -3.0}, "c0: got -3; must be a finite number > 0"),
        ({"density_band": (1.1, 1.2)}, "density_band: got (1.1, 1.2); need 0 < lo < 1 < hi"),
        ({"clamp_wall_pressure": 1}, "clamp_wall_pressure: got 1; must be a bool"),
    ],
)
def test_scenario_validate_uses_the_solver_validation(changes, message):
    sc = get("single", dx=0.02, **changes)
    with pytest.raises(rsph.ConfigError) as err:
        sc.validate()
    assert str(err.value) == message
    # the very message the solver gives for the same value
    with pytest.raises(rsph.ConfigError) as err:
        rsph.SolverParams(**changes)
    assert str(err.value) == message


def test_cli_selectors_reach_meta_json_and_bad_ones_are_refused(tmp_path, capsys):
    out = tmp_path / "run"
    sets = [f"{n}={SELECTORS[n]['default']}" for n in ("kernel", "density_diffusion")]
    argv = ["run", "single", "--dx", "0.02", "--t-end", "0.002", "--out", str(out)]
    argv += ["--threads", "1", "--quiet", "--set", sets[0], "--set", sets[1], "--set", "mu=2e-3"]
    assert main(argv) == 0, capsys.readouterr().err
    meta = json.loads((out / "meta.json").read_text())
    for name in SELECTORS:
        assert meta["parameters"][name] == SELECTORS[name]["default"], name
        assert meta["scenario"][name] == SELECTORS[name]["default"], name
    assert meta["parameters"]["mu"] == 2e-3 and meta["scenario"]["mu"] == 2e-3
    capsys.readouterr()
    code = main(
        [
            "run",
            "single",
            "--dx",
            "0.02",
            "--out",
            str(tmp_path / "b"),
            "--quiet",
            "--set",
            "kernel=cubic",
        ]
    )
    err = capsys.readouterr().err
    assert code == 1
    assert "kernel: got 'cubic'; allowed values are 'wendland_c2' and 'wendland_c4'" in err
    assert not (tmp_path / "b" / "meta.json").exists()


def test_fused_multiply_add_is_recorded_and_loop_independent(tmp_path, capsys):
    # multiply_add changes results (a physics parameter): meta.json records it, and within it
    # every neighbour loop this CPU runs gives the same bits
    out = tmp_path / "run"
    argv = ["run", "single", "--dx", "0.02", "--t-end", "0.002", "--out", str(out)]
    assert main([*argv, "--threads", "1", "--quiet", "--set", "multiply_add=fused"]) == 0
    meta = json.loads((out / "meta.json").read_text())
    assert meta["parameters"]["multiply_add"] == "fused"
    assert meta["scenario"]["multiply_add"] == "fused"
    assert SCHEMA["multiply_add"]["group"] == "physics"
    states = {}
    for arith in ("separate", "fused"):
        for loop in ("scalar", "avx2", "avx512"):
            sim = get("single", dx=0.02, multiply_add=arith).build(threads=1)
            try:
                sim.set_simd(loop)
            except rsph.ConfigError:
                continue  # this CPU has no such loop (or no FMA for it)
            sim.step(10)
            bits = np.concatenate([sim.positions.ravel(), sim.velocities.ravel(), sim.density])
            states.setdefault(arith, []).append(bits.view(np.uint64).copy())
    for arith, runs in states.items():
        for b in runs[1:]:
            np.testing.assert_array_equal(b, runs[0], err_msg=arith)
    assert not np.array_equal(states["fused"][0], states["separate"][0])


def test_wall_face_distance_is_the_solvers_and_bitwise_the_formula():
    rng = np.random.default_rng(7)
    pts = rng.uniform(-1.0, 3.0, size=(1000, 2))
    for wall, face in [("left", 0.0), ("right", 2.0), ("bottom", 0.0), ("top", 1.3)]:
        zone = rsph.DampingZone(wall, face)
        d = zone.distance(pts)
        # the arithmetic the metrics wrote before: x - face, face - x, y - face, face - y
        want = {
            "left": pts[:, 0] - face,
            "right": face - pts[:, 0],
            "bottom": pts[:, 1] - face,
            "top": face - pts[:, 1],
        }[wall]
        np.testing.assert_array_equal(d, want)


def test_cfl_follows_the_integrator_unless_given():
    # The time-step study (docs/performance.md) chose RK4 at CFL 1.0; the paper's
    # predictor-corrector keeps its 0.25 when selected alone.
    rk4 = rsph.SolverParams()
    assert (rk4.integrator, rk4.acoustic_cfl, rk4.force_cfl) == ("rk4", 1.0, 1.0)
    assert rk4.evaluations_per_step == 4
    pc = rsph.SolverParams(integrator="predictor_corrector")
    assert (pc.acoustic_cfl, pc.force_cfl, pc.evaluations_per_step) == (0.25, 0.25, 2)
    given = rsph.SolverParams(integrator="predictor_corrector", cfl=0.4, cfl_force=0.3)
    assert (given.acoustic_cfl, given.force_cfl) == (0.4, 0.3)
    with pytest.raises(rsph.ConfigError, match=r"cfl: got 1.5; allowed range is \(0, 1\]"):
        rsph.SolverParams(cfl=1.5)
    # The step the solver takes is the one these name: at rest (no acceleration but gravity)
    # the first step is min(cfl h / c0, cfl_force sqrt(h / g)).
    pos = np.array([[0.0, 0.0], [0.01, 0.0]])
    for params in (rk4, pc, given):
        sim = rsph.Simulation(
            pos,
            np.zeros((0, 2)),
            dx=0.01,
            c0=30.0,
            integrator=params.integrator,
            cfl=params.cfl,
            cfl_force=params.cfl_force,
        )
        sim.step(1)
        h = 0.02
        want = min(params.acoustic_cfl * h / 30.0, params.force_cfl * (h / 9.81) ** 0.5)
        assert sim.time == pytest.approx(want, rel=1e-12)
