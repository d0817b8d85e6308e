#!/usr/bin/env python3
"""armsim from Python, first steps: load the UR5, run a short experiment, plot the elbow's tracking
error e(t) for PD alone ("none") and the neuro-fuzzy compensator ("nn_fuzzy"), then put a
controller of your own in the loop (a PID, written in Python) and plot it beside them.

    pip install ./python matplotlib
    python examples/first_steps.py [--out first_steps]

It writes OUT/errors.png and prints each controller's steady-state error on the last hold. The
numbers come from the run; nothing is tuned to look good. Takes about half a minute (the networks
are trained once, then cached).
"""

import argparse
import pathlib

import numpy as np

import armsim

ROOT = pathlib.Path(__file__).resolve().parents[1]

# Two elbow moves of 0.1 rad, each held 2 s; two repetitions, so that nn_fuzzy's gain has adapted
# once by the second (the one plotted). The elbow's friction is 20% above what its network learned.
SPEC = f"""
robot = "{ROOT}/robots/ur5"
engine = "featherstone"
modes = ["none", "nn_fuzzy"]
repetitions = 2
[friction_variation]
elbow_joint = 1.2
[[trajectory.segments]]
duration = 1.0
hold = 2.0
targets = {{ elbow_joint = 0.1 }}
[[trajectory.segments]]
duration = 1.0
hold = 2.0
targets = {{ elbow_joint = 0.0 }}
[outputs]
plots = false
"""

JOINT = "elbow_joint"
# A hold has settled where e moves less than this over its last half second [°]: a fifth of the
# fuzzy dead band (0.05°, Table I), so that a settled figure is one the fuzzy gain would act on.
SETTLED_DEG = 0.01


def pid(sim, joint, integral_time):
    """A controller of one's own: the built-in PD (+ the spec's gravity feed-forward) with integral
    action on `joint` while its reference holds, Kp/Ti ∫e dt (Ti = `integral_time` [s]), reset when
    the reference moves again. The textbook answer to a steady-state error; against stick-slip
    friction it can hunt. Returns t [s] and the joint's e [°]."""
    comps = [sim.compensator(j) for j in range(len(sim.joints))]
    dt = sim.control_period
    integral = 0.0
    times, errors = [], []
    while sim.period < sim.steps:
        o = sim.observe()
        torques = []
        for j, c in enumerate(comps):
            e = o["q_ref"][j] - o["q"][j]
            control = c.pd_torque(e, o["qd_ref"][j] - o["qd"][j]) + o["feedforward"][j]
            if j == joint:
                integral = integral + e * dt if o["holding"][j] else 0.0
                control += c.kp / integral_time * integral
            torques.append(control)
        sim.step(torques)
        times.append(o["t"])
        errors.append(o["q_ref"][joint] - o["q"][joint])
    return np.array(times), np.degrees(errors)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="first_steps", help="folder for errors.png")
    p.add_argument("--ti", type=float, default=0.5, help="your PID's integral time [s]")
    a = p.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    robot = armsim.Robot.load(ROOT / "robots/ur5")
    print(f"{robot.name}: {robot.dof} joints; g(0) = {np.round(robot.gravity(np.zeros(robot.dof)), 2)} N·m")

    experiment = armsim.Experiment.from_toml(SPEC)
    run = experiment.run(progress=False)
    curves = {}
    for mode in run.summary["modes"]:
        s = run.samples(mode, -1)
        curves[mode] = (s["t_s"], np.degrees(s[f"{JOINT}.e_rad"]))

    sim = armsim.Sim(experiment, mode="none")
    curves[f"PID, Ti = {a.ti} s (yours)"] = pid(sim, sim.joints.index(JOINT), a.ti)

    for name, (t, e) in curves.items():
        last = e[t >= t[-1] - 0.5]  # the last half second of the last hold
        if np.ptp(last) <= SETTLED_DEG:
            print(f"{name:>24}: settled, e = {last.mean():+.4f}° over the last 0.5 s")
        else:
            print(f"{name:>24}: not settled, e moved {np.ptp(last):.4f}° in the last 0.5 s (ends at {e[-1]:+.4f}°)")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: pip install matplotlib for the plot")
        return
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, (t, e) in curves.items():
        ax.plot(t, e, label=name, lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{JOINT} e = q_ref − q [°]")
    ax.set_title("UR5 elbow, second repetition (the Sim's own loop runs one)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "errors.png", dpi=120)
    print(f"wrote {out / 'errors.png'}")


if __name__ == "__main__":
    main()
