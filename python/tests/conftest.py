"""Shared fixtures: the repository root (robots/, assets/) and a short spec."""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

SHORT = """
robot = "{root}/robots/ur5"
engine = "featherstone"
modes = ["none", "nn_fuzzy"]
repetitions = 2
[friction_variation]
elbow_joint = 1.2
[trajectory]
[[trajectory.segments]]
duration = 1.0
hold = 1.0
targets = {{ elbow_joint = 0.1 }}
[[trajectory.segments]]
duration = 1.0
hold = 1.0
targets = {{ elbow_joint = 0.0 }}
[outputs]
plots = false
"""


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def short_spec(tmp_path_factory):
    """A two-segment elbow move on the UR5, PD alone and nn_fuzzy, two repetitions."""
    path = tmp_path_factory.mktemp("spec") / "short.toml"
    path.write_text(SHORT.format(root=ROOT))
    return path


@pytest.fixture(scope="session")
def armsim_bin():
    """The CLI binary to compare with (ARMSIM_BIN, set by crates/armsim-cli/tests/python.rs)."""
    path = os.environ.get("ARMSIM_BIN")
    if not path:
        pytest.skip("ARMSIM_BIN is not set: run through `cargo test -p armsim-cli --test python`")
    return path
