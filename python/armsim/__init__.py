"""armsim: robot manipulators whose joints are harmonic drives with stick-slip friction, each
compensated by its own small neural network scaled by a fuzzy-logic gain.

The numbers come from the same Rust code as the ``armsim`` command line:

- :class:`Robot` -- a URDF or robot folder and its rigid-body dynamics (FK, Jacobian, RNEA, CRBA,
  ABA, gravity) on numpy arrays, joints in the order of ``Robot.joints``;
- :class:`Experiment` -- an arm experiment spec (the TOML ``armsim run`` reads); ``run()`` returns a
  :class:`Run` whose ``summary`` equals summary.json and whose ``samples(mode, repetition)`` are
  the recording's columns as numpy arrays;
- :class:`Sim` -- the experiment's arm stepped one control period at a time under the caller's
  motor torques (a controller of one's own in the loop) or the built-in law, with each joint's
  :class:`JointCompensator` (PD, the trained network, Eq. 12) to call or replace.

Units are SI (rad, rad/s, N·m, kg·m², s). Errors armsim reports raise :class:`ArmsimError` with the
CLI's message; bad arrays raise ``ValueError`` naming the argument.
"""

from ._native import ArmsimError, Experiment, JointCompensator, Robot, Run, Sim, __version__

__all__ = [
    "ArmsimError",
    "Experiment",
    "JointCompensator",
    "Robot",
    "Run",
    "Sim",
    "__version__",
    "samples_frame",
]


def samples_frame(run: Run, mode: str, repetition: int = -1):
    """``run.samples(mode, repetition)`` as a pandas DataFrame indexed by ``t_s`` (needs pandas)."""
    import pandas as pd

    columns = run.samples(mode, repetition)
    return pd.DataFrame(columns).set_index("t_s")
