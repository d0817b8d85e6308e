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
  :class:`JointCompensator` (PD, the trained network, Eq. 12) to call or replace;
- :func:`identify` and :func:`synthesize_log` -- ``armsim identify``: a drive's friction from a
  bench log, and a bench log from an actuator file;
- ``Robot.snapshot`` and ``Run.snapshot`` -- images as (H, W, 3) uint8 arrays; ``Run.render`` -- an
  MP4, as ``armsim render`` makes it; :class:`Camera` the view.

Units are SI (rad, rad/s, N·m, kg·m², s). Errors armsim reports raise :class:`ArmsimError` with the
CLI's message; bad arrays raise ``ValueError`` naming the argument.
"""

from ._native import (
    ArmsimError,
    Camera,
    Experiment,
    FuzzyGain,
    JointCompensator,
    Robot,
    Run,
    Sim,
    __version__,
    identify,
    synthesize_log,
)

__all__ = [
    "ArmsimError",
    "Camera",
    "Experiment",
    "FuzzyGain",
    "JointCompensator",
    "Robot",
    "Run",
    "Sim",
    "__version__",
    "identify",
    "samples_frame",
    "synthesize_log",
]


def samples_frame(run: Run, mode: str, repetition: int = -1):
    """``run.samples(mode, repetition)`` as a pandas DataFrame indexed by ``t_s`` (needs pandas)."""
    import pandas as pd

    columns = run.samples(mode, repetition)
    return pd.DataFrame(columns).set_index("t_s")
