#!/usr/bin/env python3
"""The cost of one control period called from Python: armsim's Sim against MuJoCo's mj_step on the
same UR5 (robots/ur5/robot.urdf, which MuJoCo compiles itself), alternated in one run.

    python3 -m venv /tmp/ovh && /tmp/ovh/bin/pip install mujoco numpy ./python
    /tmp/ovh/bin/python scripts/python_step_overhead.py [--steps N] [--rounds R]

What is timed, per call, from Python, in alternated rounds:
- MuJoCo: `mujoco.mj_step(model, data)` with `data.ctrl` left at zero on the UR5 URDF as MuJoCo
  compiles it (a rigid arm: no drives, no friction model, no controller; 1 ms step), once with its
  contacts (the falling arm touches itself: mesh collision runs every step) and once with contacts
  disabled, which is the like-for-like case: armsim's arm has no contacts.
- armsim `Sim.step_builtin()`: one 1 ms control period of the small-move experiment in nn_fuzzy on
  the Featherstone engine: six elastic drives with Gomes-Rosa friction, PD + G, six networks and
  Eq. 12 (all in Rust); returning the state dict (8 arrays and the time), and with `state=False` (None, as
  mj_step returns).
- armsim `Sim.observe()` + `Sim.step(T, state=False)`: the same period with the torques chosen in
  Python (here the built-in controller's, kept from the last period), the call pattern of a Python
  controller; observe builds a dict of 14 arrays, two lists and two times; `observe_into(buf)` writes the same readings into
  an array the caller keeps, as MuJoCo's `data` fields are read.
Nothing of MuJoCo is committed. The ratio is what it costs to call each from Python, not a claim
that the two simulate the same physics.
"""
import argparse
import os
import pathlib
import time

import mujoco
import numpy as np

import armsim

ROOT = pathlib.Path(__file__).resolve().parents[1]


def per_call_us(f, steps):
    t = time.perf_counter()
    for _ in range(steps):
        f()
    return (time.perf_counter() - t) / steps * 1e6


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args()
    os.chdir(ROOT)
    model = mujoco.MjModel.from_xml_path(str(ROOT / "robots/ur5/robot.urdf"))
    model.opt.timestep = 1e-3
    data = mujoco.MjData(model)
    exp = armsim.Experiment.from_toml("assets/experiments/small_moves.toml")
    rows = []
    for r in range(a.rounds):
        row = {}
        for name, flags in [("mj_step, contacts", 0), ("mj_step, no contacts", mujoco.mjtDisableBit.mjDSBL_CONTACT)]:
            model.opt.disableflags = flags
            mujoco.mj_resetData(model, data)
            row[name] = per_call_us(lambda: mujoco.mj_step(model, data), a.steps)
        sim = armsim.Sim(exp, mode="nn_fuzzy", engine="featherstone")
        row["Sim.step_builtin()"] = per_call_us(sim.step_builtin, a.steps)
        sim = armsim.Sim(exp, mode="nn_fuzzy", engine="featherstone")
        row["Sim.step_builtin(state=False)"] = per_call_us(lambda: sim.step_builtin(state=False), a.steps)
        sim2 = armsim.Sim(exp, mode="nn_fuzzy", engine="featherstone")
        torques = sim2.observe()["motor_torque"]

        def own():
            sim2.observe()
            sim2.step(torques, state=False)

        row["observe() + step(T, state=False)"] = per_call_us(own, a.steps)
        sim3 = armsim.Sim(exp, mode="nn_fuzzy", engine="featherstone")
        buf = np.zeros((len(sim3.readings), len(sim3.joints)))
        sim3.observe_into(buf)
        tm = buf[sim3.readings.index("motor_torque")].copy()

        def into():
            sim3.observe_into(buf)
            sim3.step(tm, state=False)

        row["observe_into(buf) + step(T, state=False)"] = per_call_us(into, a.steps)
        rows.append(row)
        base = row["mj_step, no contacts"]
        print(f"round {r + 1}: " + "; ".join(f"{k} {v:.2f} us ({v / base:.2f}x)" for k, v in row.items()))
    print(f"MuJoCo {mujoco.__version__}, armsim {armsim.__version__}; ratios to mj_step without contacts")
    for k in rows[0]:
        vals = [row[k] for row in rows]
        print(f"  {k:42} {min(vals):6.2f}-{max(vals):6.2f} us")


if __name__ == "__main__":
    main()
