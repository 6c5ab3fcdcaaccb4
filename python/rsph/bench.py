"""``rsph bench``: particle-steps per second of the full step on a named case.

A benchmark, not a test: it builds the case, takes a warm-up of ``steps // 5`` steps (at least
5), then times ``steps`` steps and reports throughput over all particles (fluid + wall) and
over fluid particles only, the wall time per stage (neighbour search including the counting
sort into cells, Adami walls, ``L`` matrix and density gradient, forces, integration), the
solver's heap bytes per particle and the process's peak resident memory. Each step evaluates
the right-hand side twice (predictor–corrector).
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import sys
import time
from typing import Any

from . import __version__, _core, scenarios

__all__ = ["bench", "cli_bench"]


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
) -> dict[str, Any]:
    """Run the benchmark and return its figures (see the module docstring)."""
    sc = scenarios.get(case, dx=dx, h_factor=h_factor)
    sim = sc.build(threads=threads)
    n_fluid, n_wall = sim.n_fluid, sim.n_wall
    n = n_fluid + n_wall
    if steps is None:
        # About 10–20 s at the speeds this solver reaches on two cores.
        steps = int(min(2000, max(20, round(3.0e7 / n))))
    warmup = max(5, steps // 5)
    sim.step(warmup)
    before = sim.stage_times()
    t0 = time.perf_counter()
    sim.step(steps)
    wall = time.perf_counter() - t0
    after = sim.stage_times()
    stages = {k: after[k] - before[k] for k in after}
    heap = sim.heap_bytes()
    peak_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {
        "case": case,
        "dx": dx,
        "h_factor": h_factor,
        "threads": sim.threads,
        "particles": n,
        "fluid_particles": n_fluid,
        "wall_particles": n_wall,
        "steps": steps,
        "warmup_steps": warmup,
        "simulated_time_s": sim.time,
        "wall_time_s": wall,
        "particle_steps_per_s": n * steps / wall,
        "fluid_particle_steps_per_s": n_fluid * steps / wall,
        "stage_seconds": stages,
        "heap_bytes": heap,
        "bytes_per_particle": heap / n,
        "peak_rss_bytes": peak_rss,
        "rsph_version": __version__,
        "cpu": _cpu_model(),
        "simd": _core.simd(),
    }


def cli_bench(args: argparse.Namespace) -> int:
    """Entry point of ``rsph bench``."""
    result = bench(args.case, args.dx, args.h_factor, args.steps, args.threads)
    if args.json:
        print(json.dumps(result))
        return 0
    r = result
    print(
        f"rsph bench: case {r['case']}, dx = {r['dx']} m, h = {r['h_factor']} dx, "
        f"{r['threads']} thread(s), {r['particles']} particles "
        f"({r['fluid_particles']} fluid + {r['wall_particles']} wall), {r['steps']} steps, "
        f"{r['simd']} neighbour loops"
    )
    print(
        f"  {r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s "
        f"({r['fluid_particle_steps_per_s'] / 1e6:.3f} M fluid), wall {r['wall_time_s']:.2f} s"
    )
    total = sum(r["stage_seconds"].values()) or 1.0
    for k, v in r["stage_seconds"].items():
        print(f"  {k:<12} {v:8.3f} s  {100 * v / total:5.1f} %")
    print(
        f"  memory: {r['bytes_per_particle']:.0f} B/particle in the solver, "
        f"peak RSS {r['peak_rss_bytes'] / 2**20:.0f} MiB"
    )
    sys.stdout.flush()
    return 0
