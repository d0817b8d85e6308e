"""The step-level Sim: a PD + compensation loop written in Python reproduces the built-in
nn_fuzzy controller bit for bit, and the built-in steps reproduce `Experiment.run`'s recording."""

import numpy as np
import pytest

import armsim


def python_controller_step(sim, comps, gains):
    """What the arm's step does for each joint, written with the Sim's readings and each joint's
    JointCompensator: PD (+ the feed-forward), then Eq. 12; T_m(k) applied, T_m(k+1) kept."""
    o = sim.observe()
    applied, nxt = [], []
    for j, c in enumerate(comps):
        control = c.pd_torque(o["q_ref"][j] - o["q"][j], o["qd_ref"][j] - o["qd"][j])
        if sim.has_feedforward:
            control = control + o["feedforward"][j]
        gain = gains[j][0 if o["sense"][j] > 0 else 1]
        applied.append(c.motor_torque)
        nxt.append(c.next(control, o["rotor_velocity"][j], o["rotor_load"][j],
                          bool(o["holding"][j]), gain))
    state = sim.step(applied)
    for c, x in zip(comps, nxt):
        c.motor_torque = x
    return state


@pytest.mark.parametrize("gains", [1.0, 1.15])
def test_a_python_loop_reproduces_the_builtin_nn_fuzzy_exactly(short_spec, gains):
    e = armsim.Experiment.from_toml(str(short_spec))
    builtin = armsim.Sim(e, mode="nn_fuzzy")
    mine = armsim.Sim(e, mode="nn_fuzzy")
    comps = [mine.compensator(j) for j in range(len(mine.joints))]
    assert comps[2].name == "elbow_joint" and comps[2].compensates
    g = [[gains, 1.0 / gains]] * len(comps)
    reach = 0.0
    while builtin.period < builtin.steps:
        a = builtin.step_builtin(g)
        b = python_controller_step(mine, comps, g)
        reach = max(reach, b["q"][2])
        for key in ("q", "qd", "rotor_angle", "rotor_velocity", "motor_torque", "link_torque"):
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"{key} at t = {a['t']}")
    # The elbow moved out to its 0.1 rad target and the compensators were at work.
    assert reach > 0.09 and mine.period == builtin.steps
    assert any(c.estimated_friction != 0.0 for c in comps)


def test_the_builtin_steps_are_the_runs_first_repetition(short_spec):
    """nn_fuzzy's first repetition runs at gain 1: the Sim's built-in steps give its recording
    row by row, to the recording's eight significant digits (a relative rounding of 5e-8)."""
    e = armsim.Experiment.from_toml(str(short_spec))
    rec = e.run(progress=False).samples("nn_fuzzy", 1)
    sim = armsim.Sim(e, mode="nn_fuzzy")
    every = round((rec["t_s"][1] - rec["t_s"][0]) / sim.control_period)
    q = []
    for k in range(sim.steps):
        if k % every == 0:
            q.append(sim.observe()["q"][2])
        sim.step_builtin()
    np.testing.assert_allclose(q[: len(rec["t_s"])], rec["elbow_joint.q_rad"], rtol=5e-8, atol=1e-15)


def test_bad_sim_input_is_named(short_spec):
    e = armsim.Experiment.from_toml(str(short_spec))
    sim = armsim.Sim(e, mode="none")
    with pytest.raises(ValueError, match="motor_torques has 2 values"):
        sim.step([0.0, 0.0])
    with pytest.raises(ValueError, match=r"motor_torques\[1\] = NaN"):
        sim.step([0.0, float("nan"), 0, 0, 0, 0])
    with pytest.raises(ValueError, match="joint `nope`"):
        sim.compensator("nope")
    with pytest.raises(ValueError, match="mode = \"pid\""):
        armsim.Sim(e, mode="pid")
    # A torque far beyond any drive's spins the rotor away: the run stops naming the joint.
    with pytest.raises(armsim.ArmsimError, match="blow-up at t = .* joint `shoulder_pan_joint`"):
        for _ in range(1000):
            sim.step([1e6, 0, 0, 0, 0, 0])


def test_reference_is_what_observe_reads(short_spec):
    sim = armsim.Sim(armsim.Experiment.from_toml(str(short_spec)), mode="none")
    moved = 0.0
    while sim.period < sim.steps:
        o = sim.observe()
        if sim.period % 97 == 0:
            r = sim.reference(o["t_trajectory"])
            for key in ("q_ref", "qd_ref", "qdd_ref"):
                np.testing.assert_array_equal(r[key], o[key], err_msg=f"{key} at t = {o['t']}")
            moved = max(moved, abs(r["qd_ref"][2]))
        sim.step_builtin()
    assert moved > 0.01, "the reference was sampled while the elbow moved"
    with pytest.raises(ValueError, match="t = inf"):
        sim.reference(float("inf"))


def test_a_step_without_its_state_changes_nothing_but_the_return(short_spec):
    e = armsim.Experiment.from_toml(str(short_spec))
    a, b = armsim.Sim(e, mode="nn_fuzzy"), armsim.Sim(e, mode="nn_fuzzy")
    for k in range(300):
        sa = a.step_builtin()
        assert b.step_builtin(state=False) is None
        np.testing.assert_array_equal(sa["q"], b.q)
        np.testing.assert_array_equal(sa["qd"], b.qd)
    torques = a.observe()["motor_torque"]
    sa = a.step(torques)
    assert b.step(torques, state=False) is None
    np.testing.assert_array_equal(sa["q"], b.q)


def test_observe_into_fills_the_callers_array_with_observes_readings(short_spec):
    e = armsim.Experiment.from_toml(str(short_spec))
    a, b = armsim.Sim(e, mode="nn_fuzzy"), armsim.Sim(e, mode="nn_fuzzy")
    out = np.zeros((len(b.readings), len(b.joints)))
    for k in range(1200):
        o = a.observe()
        t = b.observe_into(out)
        assert t == o["t"]
        for row, name in enumerate(b.readings):
            np.testing.assert_array_equal(out[row], np.asarray(o[name], float), err_msg=f"{name} at {t}")
        a.step_builtin(state=False)
        b.step_builtin(state=False)
    with pytest.raises(ValueError, match="shape"):
        b.observe_into(np.zeros((3, 6)))
    with pytest.raises(ValueError, match="contiguous"):
        b.observe_into(np.zeros((len(b.joints), len(b.readings))).T)


def test_the_fuzzy_gain_follows_tables_one_and_two(short_spec):
    """Closed forms from Tables I-II: |e| = 0.4° is half S (peak 0.3°, output w1 = 1.05) and half M
    (peak 0.5°, w2 = 1.10), so ŵ = (1.05 + 1.10) / 2 = 1.075; passing the reference mirrors each
    output to 2 − w (Eq. 9): 0.925. Rounding: two products and a sum, within 1e-15."""
    sim = armsim.Sim(armsim.Experiment.from_toml(str(short_spec)), mode="none")
    g = sim.fuzzy_gain()
    assert g.gain == 1.0 and g.status == "initial"
    assert g.table == ([0.05, 0.3, 0.5, 0.7, 1.0], [1.05, 1.10, 1.15, 1.20, 1.25])
    assert g.factor(0.4, 1.0) == pytest.approx(1.075, abs=1e-15)
    assert g.factor(-0.4, 1.0) == pytest.approx(0.925, abs=1e-15)
    assert g.update(0.4, 1.0) == pytest.approx(1.075, abs=1e-15) and g.status == "adapting"
    assert g.update(0.01, 1.0) == pytest.approx(1.075, abs=1e-15) and g.status == "in_dead_band"
    # An unsettled window: the paper's rule keeps the gain; the evidence rule (the arm's default)
    # judges the approaching window by the paper's table on its error.
    if g.rule == "paper":
        assert g.update(0.8, 1.0, settled=False) == pytest.approx(1.075, abs=1e-15)
        assert g.status == "unsettled"
    else:
        assert g.rule == "evidence"
        assert g.update(0.8, 1.0, settled=False) == pytest.approx(1.075 * g.factor(0.8, 1.0), abs=1e-15)
        assert g.status == "approaching"
    with pytest.raises(ValueError, match="move_sign"):
        g.update(0.4, 0.5)


def test_a_sim_from_a_robot_holds_at_home(root):
    sim = armsim.Sim.from_robot(root / "robots/ur5", mode="none", duration=0.5)
    assert sim.steps == 500 and len(sim.joints) == 6
    o = sim.observe()
    np.testing.assert_array_equal(o["qd_ref"], np.zeros(6))
    start = o["q"].copy()
    while sim.period < sim.steps:
        sim.step_builtin(state=False)
    # PD alone holds the arm where it started, in static equilibrium, to well under a degree.
    assert np.degrees(np.abs(sim.q - start)).max() < 0.5
    with pytest.raises(ValueError, match="duration"):
        armsim.Sim.from_robot(root / "robots/ur5", duration=0.0)
    with pytest.raises(armsim.ArmsimError, match="nowhere"):
        armsim.Sim.from_robot(root / "robots/nowhere")
