#!/usr/bin/env python3
"""MuJoCo's physics steps per second on a URDF arm, for the step row of docs/measurements.md
(issue 30): the rigid arm (MuJoCo has no elastic drive), 1 ms Euler steps, no contacts, stepped in C
by `mujoco.rollout` (one thread, one rollout of `--steps` steps from a random pose), the median of
five rollouts. Collision detection is off, as armsim's Featherstone engine has none; `--contacts`
keeps it on. Nothing of MuJoCo is committed; install it in a scratch venv,
  python3 -m venv /tmp/mj && /tmp/mj/bin/pip install mujoco numpy
  /tmp/mj/bin/python scripts/bench_mujoco_step.py robots/ur5/robot.urdf [--steps N]
and run `armsim bench sim --json` beside it, alternating.
"""
import argparse
import json
import time

import mujoco
import mujoco.rollout
import numpy as np


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("urdf")
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--contacts", action="store_true", help="keep collision detection on")
    args = parser.parse_args()
    model = mujoco.MjModel.from_xml_path(args.urdf)
    model.opt.timestep = 1e-3
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    if not args.contacts:
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    data.qpos[:] = rng.uniform(-1.0, 1.0, model.nq)
    mujoco.mj_forward(model, data)
    state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    rates = []
    for _ in range(5):
        t = time.perf_counter()
        mujoco.rollout.rollout(model, data, state[None, :], nstep=args.steps)
        rates.append(args.steps / (time.perf_counter() - t))
    rates.sort()
    print(json.dumps({"mujoco": mujoco.__version__, "dof": model.nv, "contacts": args.contacts,
                      "steps_per_s": rates[2]}))


if __name__ == "__main__":
    main()
