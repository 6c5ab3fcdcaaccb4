"""``rsph bench``: particle-steps per second of the full step on a named case.

A benchmark, not a test: it builds the case, takes a warm-up of ``steps // 5`` steps (at least
5), then times ``steps`` steps and reports throughput over all particles (fluid + wall) and
over fluid particles only, the wall time per stage (neighbour search including the counting
sort into cells, Adami walls, ``L`` matrix and density gradient, forces, integration), the
solver's heap bytes per particle and the process's peak resident memory, and right-hand-side
evaluations per second (two per predictor–corrector step, four per RK4 step), and the CPU time
of the timed steps (user + system, all threads: particle-steps per CPU-second is the figure
machine load disturbs least; on an idle machine wall time x threads is close to it). ``--simd
avx512,avx2 --rounds 5`` times several neighbour loops on the same run, interleaved; a loop
named ``LOOP+fma`` (``avx2+fma``, ``avx512+fma``, ``scalar+fma``) runs with the solver parameter
``multiply_add = "fused"`` on a second simulation of the same case, interleaved with the rest.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import sys
import time
from collections.abc import Sequence
from typing import Any

from . import __version__, _core, scenarios

__all__ = ["bench", "cli_bench"]


def _cpu_seconds() -> float:
    """User + system CPU time of this process (all solver threads), in seconds."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def bench(
    case: str = "single",
    dx: float = 0.005,
    h_factor: float = 2.0,
    steps: int | None = None,
    threads: int | None = None,
    simd: Sequence[str] | None = None,
    rounds: int = 1,
    dim: int = 2,
) -> dict[str, Any]:
    """Run the benchmark and return its figures (see the module docstring).

    ``simd`` names the neighbour loops to time (``"avx512"``, ``"avx2"``, ``"scalar"``; default:
    AVX2 where the CPU has it). With several, each of ``rounds`` rounds times ``steps`` steps
    with every loop in turn, in alternating order (ABBA…), on the same simulation, so that
    machine load and the state's evolution fall on all loops alike; results do not depend on
    the loop (bitwise), only speed does. A name ``LOOP+fma`` times ``LOOP`` with
    ``multiply_add = "fused"`` (a result-changing solver parameter, so on a second simulation
    of the same case, built and warmed up alike; its state differs from the first one's at
    round-off). The top-level figures are the first loop's median round; ``loops`` has every
    loop's rounds and medians. ``dim = 3`` times the case's 3D analogue
    (``scenarios.get(case, dim=3)``).
    """
    sc = scenarios.get(case, dx=dx, h_factor=h_factor, dim=dim)
    sims = {"separate": sc.build(threads=threads)}
    loops = list(simd) if simd else [sims["separate"].simd]

    def split(name: str) -> tuple[str, str]:
        base, fma, rest = name.partition("+fma")
        if rest:
            raise _core.ConfigError(f"simd: got {name!r}; a loop name, optionally + '+fma'")
        return base, ("fused" if fma else "separate")

    for name in loops:
        base, arith = split(name)
        if arith not in sims:
            sc_fused = scenarios.get(case, dx=dx, h_factor=h_factor, dim=dim, multiply_add=arith)
            sims[arith] = sc_fused.build(threads=threads)
        sims[arith].set_simd(base)  # refuses a loop this CPU lacks, before any timing
    sim = sims[split(loops[0])[1]]
    rhs_per_step = sim.solver_params.evaluations_per_step
    n_fluid, n_wall = sim.n_fluid, sim.n_wall
    n = n_fluid + n_wall
    if steps is None:
        # About 10–20 s at the speeds this solver reaches on two cores.
        steps = int(min(2000, max(20, round(3.0e7 / n))))
    warmup = max(5, steps // 5)
    for name in loops:
        base, arith = split(name)
        if sims[arith].n_steps == 0:
            sims[arith].set_simd(base)
            sims[arith].step(warmup)
    timed: dict[str, list[dict[str, Any]]] = {name: [] for name in loops}
    for k in range(max(1, rounds)):
        for name in loops if k % 2 == 0 else loops[::-1]:
            base, arith = split(name)
            sim = sims[arith]
            sim.set_simd(base)
            before = sim.stage_times()
            cpu0 = _cpu_seconds()
            t0 = time.perf_counter()
            sim.step(steps)
            wall = time.perf_counter() - t0
            cpu = _cpu_seconds() - cpu0
            after = sim.stage_times()
            timed[name].append(
                {
                    "wall_time_s": wall,
                    "cpu_time_s": cpu,
                    "particle_steps_per_s": n * steps / wall,
                    "particle_steps_per_cpu_s": n * steps / cpu if cpu > 0 else None,
                    "rhs_per_s": rhs_per_step * steps / wall,
                    "stage_seconds": {key: after[key] - before[key] for key in after},
                }
            )

    def median_round(rs: list[dict[str, Any]]) -> dict[str, Any]:
        return sorted(rs, key=lambda r: r["wall_time_s"])[(len(rs) - 1) // 2]

    sim = sims[split(loops[0])[1]]
    first = median_round(timed[loops[0]])
    wall = first["wall_time_s"]
    heap = sim.heap_bytes()
    peak_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {
        "case": case,
        "dim": dim,
        "dx": dx,
        "h_factor": h_factor,
        "threads": sim.threads,
        "particles": n,
        "fluid_particles": n_fluid,
        "wall_particles": n_wall,
        "steps": steps,
        "warmup_steps": warmup,
        "rounds": max(1, rounds),
        "simulated_time_s": sim.time,
        "wall_time_s": wall,
        "particle_steps_per_s": n * steps / wall,
        "cpu_time_s": first["cpu_time_s"],
        "particle_steps_per_cpu_s": first["particle_steps_per_cpu_s"],
        "fluid_particle_steps_per_s": n_fluid * steps / wall,
        "rhs_per_step": rhs_per_step,
        "rhs_per_s": rhs_per_step * steps / wall,
        "stage_seconds": first["stage_seconds"],
        "heap_bytes": heap,
        "bytes_per_particle": heap / n,
        "peak_rss_bytes": peak_rss,
        "rsph_version": __version__,
        "cpu": _cpu_model(),
        "simd": loops[0],
        "multiply_add": str(sim.params["multiply_add"]),
        "loops": {
            name: {
                "median_particle_steps_per_s": median_round(rs)["particle_steps_per_s"],
                "median_rhs_per_s": median_round(rs)["rhs_per_s"],
                "rounds": rs,
            }
            for name, rs in timed.items()
        },
    }


def cli_bench(args: argparse.Namespace) -> int:
    """Entry point of ``rsph bench``."""
    simd = [v.strip() for v in args.simd.split(",") if v.strip()] if args.simd else None
    try:
        result = bench(
            args.case,
            args.dx,
            args.h_factor,
            args.steps,
            args.threads,
            simd,
            args.rounds,
            dim=args.dim or 2,
        )
    except _core.ConfigError as exc:
        print(f"rsph bench: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result))
        return 0
    r = result
    print(
        f"rsph bench: case {r['case']} ({r['dim']}D), dx = {r['dx']} m, h = {r['h_factor']} dx, "
        f"{r['threads']} thread(s), {r['particles']} particles "
        f"({r['fluid_particles']} fluid + {r['wall_particles']} wall), {r['steps']} steps, "
        f"{r['simd']} neighbour loops"
    )
    print(
        f"  {r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s "
        f"({r['fluid_particle_steps_per_s'] / 1e6:.3f} M fluid), {r['rhs_per_s']:.1f} RHS/s, "
        f"wall {r['wall_time_s']:.2f} s, CPU {r['cpu_time_s']:.2f} s "
        f"({r['particle_steps_per_cpu_s'] / 1e6:.3f} M particle-steps per CPU-second)"
    )
    total = sum(r["stage_seconds"].values()) or 1.0
    for k, v in r["stage_seconds"].items():
        print(f"  {k:<12} {v:8.3f} s  {100 * v / total:5.1f} %")
    print(
        f"  memory: {r['bytes_per_particle']:.0f} B/particle in the solver, "
        f"peak RSS {r['peak_rss_bytes'] / 2**20:.0f} MiB"
    )
    if len(r["loops"]) > 1 or r["rounds"] > 1:
        print(f"  {r['rounds']} interleaved round(s), median per loop:")
        for name, lp in r["loops"].items():
            each = ", ".join(f"{x['particle_steps_per_s'] / 1e6:.3f}" for x in lp["rounds"])
            print(
                f"  {name:<10} {lp['median_particle_steps_per_s'] / 1e6:.3f} M particle-steps/s, "
                f"{lp['median_rhs_per_s']:.1f} RHS/s (rounds: {each})"
            )
    sys.stdout.flush()
    return 0
