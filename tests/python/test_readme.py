"""The README's Python example runs as printed (with a shorter end time)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_example_runs(capsys):
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "README has no python example"
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 16
    assert "sim.run(0.5)" in code
    exec(compile(code.replace("sim.run(0.5)", "sim.run(0.02)"), str(README), "exec"), {})
    out = capsys.readouterr().out
    assert "kinetic" in out
