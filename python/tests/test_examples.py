"""examples/first_steps.py runs as a new user runs it and prints each controller's figure."""

import re
import subprocess
import sys

import pytest


def test_first_steps_runs_and_plots(root, tmp_path):
    pytest.importorskip("matplotlib")
    out = subprocess.run(
        [sys.executable, str(root / "examples/first_steps.py"), "--out", str(tmp_path)],
        check=True, capture_output=True, text=True,
    ).stdout
    assert (tmp_path / "errors.png").stat().st_size > 10_000
    rows = [l for l in out.splitlines() if re.search(r": (settled|not settled)", l)]
    assert len(rows) == 3, out
    assert rows[0].strip().startswith("none:") and rows[1].strip().startswith("nn_fuzzy:")
