"""Ctrl-C during ``Simulation.run`` raises KeyboardInterrupt within a second."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

CHILD = """
import sys, numpy as np, rsph
sys.path.insert(0, {tests!r})
from conftest import lattice_tank, hydrostatic
fluid, walls = lattice_tank(2.0, 1.0, 0.02)
sim = rsph.Simulation(fluid, walls, dx=0.02, c0=31.3, fluid_pressure=hydrostatic(fluid, 1.0))
print("ready", flush=True)
try:
    sim.run(1000.0)
except KeyboardInterrupt:
    print("interrupted", sim.n_steps, flush=True)
    sys.exit(0)
sys.exit(3)
"""


def test_ctrl_c_interrupts_run_within_a_second(tmp_path):
    import pathlib

    tests = str(pathlib.Path(__file__).parent)
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD.format(tests=tests)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(1.0)  # let it get into the step loop
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=30)
    elapsed = time.monotonic() - sent
    assert proc.returncode == 0, out
    assert out.startswith("interrupted")
    assert int(out.split()[1]) > 0
    assert elapsed < 1.0, elapsed
