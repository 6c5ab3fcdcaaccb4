"""`rsph bench`: the figures it reports are consistent with each other and with the case."""

from __future__ import annotations

import json

import pytest

import rsph
from rsph.cli import main


def test_bench_json_reports_consistent_figures(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["bench", "--case", "single", "--dx", "0.02", "--steps", "6", "--threads", "1"]
    assert main([*argv, "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    sim = rsph.scenarios.get("single", dx=0.02).build(threads=1)
    assert (r["case"], r["dx"], r["h_factor"], r["threads"], r["steps"]) == (
        "single",
        0.02,
        2.0,
        1,
        6,
    )
    assert r["fluid_particles"] == sim.n_fluid and r["wall_particles"] == sim.n_wall
    assert r["particles"] == r["fluid_particles"] + r["wall_particles"]
    # all particles over wall time, and fluid only: the same wall time, so the ratio is exact
    assert r["particle_steps_per_s"] == pytest.approx(r["particles"] * 6 / r["wall_time_s"])
    # CPU time of the timed steps: positive, and at most wall x threads (plus the clock's tick)
    assert 0 < r["cpu_time_s"] <= r["wall_time_s"] * r["threads"] + 0.02
    assert r["particle_steps_per_cpu_s"] == pytest.approx(r["particles"] * 6 / r["cpu_time_s"])
    ratio = r["fluid_particle_steps_per_s"] / r["particle_steps_per_s"]
    assert ratio == pytest.approx(r["fluid_particles"] / r["particles"])
    stages = r["stage_seconds"]
    assert set(stages) == {"neighbors", "walls", "gradient", "forces", "integration"}
    assert all(v >= 0 for v in stages.values())
    # the stages are timed inside the step loop, so they cannot exceed its wall time
    assert sum(stages.values()) <= r["wall_time_s"] * 1.01
    # the Verlet list (≈ 60 × 4 B), the 64-byte record and the state are in the solver's heap
    assert 150 < r["bytes_per_particle"] < 1500
    assert r["heap_bytes"] == pytest.approx(r["bytes_per_particle"] * r["particles"])
    assert r["peak_rss_bytes"] > r["heap_bytes"]
    assert r["simd"] in {"avx512", "avx2", "scalar"} and r["simd"] == rsph._core.simd()
    # the default integrator, RK4: four right-hand sides per step
    assert r["rhs_per_step"] == 4 and r["rhs_per_s"] == pytest.approx(4 * 6 / r["wall_time_s"])
    assert r["warmup_steps"] >= 5 and r["simulated_time_s"] > 0


def test_bench_human_readable(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--dx", "0.02", "--steps", "3", "--h-factor", "1.3"]) == 0
    out = capsys.readouterr().out
    assert "h = 1.3 dx" in out and "M particle-steps/s" in out and "B/particle" in out
    for stage in ("neighbors", "walls", "gradient", "forces", "integration"):
        assert stage in out


def test_bench_rejects_an_unknown_case(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--case", "nope", "--dx", "0.02", "--steps", "3"]) != 0
    err = capsys.readouterr().err
    assert "nope" in err


def test_bench_times_several_loops_interleaved(capsys: pytest.CaptureFixture[str]) -> None:
    loops = [name for name in ("avx512", "avx2", "scalar") if _cpu_runs(name)]
    argv = ["bench", "--dx", "0.02", "--steps", "3", "--threads", "1", "--rounds", "3"]
    assert main([*argv, "--simd", ",".join(loops), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert list(r["loops"]) == loops and r["simd"] == loops[0]
    for lp in r["loops"].values():
        assert len(lp["rounds"]) == 3
        rates = sorted(x["particle_steps_per_s"] for x in lp["rounds"])
        assert lp["median_particle_steps_per_s"] == rates[1]
    # the warm-up and 3 rounds of 3 steps per loop ran on one simulation
    steps = r["warmup_steps"] + 3 * 3 * len(loops)
    sim = rsph.scenarios.get("single", dx=0.02).build(threads=1)
    sim.step(steps)
    assert r["simulated_time_s"] == sim.time


def _cpu_runs(name: str) -> bool:
    sim = rsph.scenarios.get("still-tank", dx=0.04).build(threads=1)
    try:
        sim.set_simd(name)
    except rsph.ConfigError:
        return False
    return True


def test_bench_refuses_an_unknown_loop(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--dx", "0.02", "--steps", "3", "--simd", "sse9"]) == 2
    err = capsys.readouterr().err
    assert "simd: got 'sse9'; allowed values are 'avx512', 'avx2' and 'scalar'" in err


def test_bench_times_fused_loops_on_a_second_simulation(capsys: pytest.CaptureFixture[str]) -> None:
    base = next(name for name in ("avx2", "scalar") if _cpu_runs(name))
    loops = [f"{base}+fma", base]
    argv = ["bench", "--dx", "0.02", "--steps", "3", "--threads", "1", "--rounds", "2"]
    assert main([*argv, "--simd", ",".join(loops), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert list(r["loops"]) == loops and r["simd"] == loops[0]
    assert r["multiply_add"] == "fused"
    assert all(len(lp["rounds"]) == 2 for lp in r["loops"].values())
    # the top-level figures are the first loop's: its simulation (multiply_add = "fused")
    # took the warm-up and 2 rounds of 3 steps, the separate one the same on its own
    sim = rsph.scenarios.get("single", dx=0.02, multiply_add="fused").build(threads=1)
    sim.step(r["warmup_steps"] + 2 * 3)
    assert r["simulated_time_s"] == sim.time


def test_bench_refuses_a_malformed_fused_loop(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--dx", "0.02", "--steps", "3", "--simd", "avx2+fmax"]) == 2
    assert "simd: got 'avx2+fmax'" in capsys.readouterr().err
