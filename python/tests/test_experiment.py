"""Experiments: the CLI's numbers, samples as arrays, bad specs named, Ctrl-C."""

import json
import os
import signal
import subprocess
import threading

import numpy as np
import pytest

import armsim

WALL = ("wall_time_s", "loop_wall_time_s", "real_time_factor")


def without_wall_times(summary):
    return {k: v for k, v in summary.items() if k not in WALL}


def test_a_run_gives_the_clis_summary_and_files(short_spec, armsim_bin, tmp_path):
    cli = tmp_path / "cli"
    subprocess.run([armsim_bin, "run", str(short_spec), "--out", str(cli)], check=True,
                   stdout=subprocess.DEVNULL)
    run = armsim.Experiment.from_toml(str(short_spec)).run(progress=False, out=tmp_path / "py",
                                                           threads=1)
    expected = json.loads((cli / "summary.json").read_text())
    assert without_wall_times(run.summary) == without_wall_times(expected)
    assert without_wall_times(json.loads((tmp_path / "py" / "summary.json").read_text())) == \
        without_wall_times(expected)
    for mode in ("none", "nn_fuzzy"):
        for rep in (1, 2):
            name = f"csv/{mode}/rep{rep:02}.csv"
            assert (tmp_path / "py" / name).read_bytes() == (cli / name).read_bytes(), name
    assert run.out == tmp_path / "py"


def test_samples_are_the_recordings_columns(short_spec):
    run = armsim.Experiment.from_toml(str(short_spec)).run(progress=False)
    assert run.complete and run.out is None
    s = run.samples("nn_fuzzy")
    last = run.samples("nn_fuzzy", 2)
    assert s.keys() == last.keys()
    np.testing.assert_array_equal(s["elbow_joint.e_rad"], last["elbow_joint.e_rad"])
    t = s["t_s"]
    assert t.dtype == np.float64 and t.ndim == 1 and len(t) > 100
    # One row every csv_every = 10 control periods of 1 ms.
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-9)
    assert len(s) == 1 + 12 * 6
    e = s["elbow_joint.e_rad"]
    # The recording keeps eight significant digits: each of e, q_ref and q is within 5e-9 rad of
    # its value at |x| ≤ 0.1 rad, so e = q_ref − q to 1.5e-8.
    np.testing.assert_allclose(e, s["elbow_joint.q_ref_rad"] - s["elbow_joint.q_rad"], atol=1.5e-8)
    # The reference reaches the target 0.1 rad and comes back.
    assert abs(s["elbow_joint.q_ref_rad"].max() - 0.1) < 1e-9
    with pytest.raises(ValueError, match="repetition 3"):
        run.samples("none", 3)
    with pytest.raises(ValueError, match='mode "nn"'):
        run.samples("nn")


def test_a_bad_spec_names_the_line_or_field(tmp_path):
    with pytest.raises(armsim.ArmsimError, match=r"line 1, column 15 \(`repetitions`\)"):
        armsim.Experiment.from_toml('repetitions = "ten"\n')
    with pytest.raises(armsim.ArmsimError, match="trajectory.segments"):
        armsim.Experiment.from_toml("repetitions = 2\n")
    with pytest.raises(armsim.ArmsimError, match="no such file"):
        armsim.Experiment.from_toml(str(tmp_path / "missing.toml"))
    with pytest.raises(armsim.ArmsimError, match="unknown field `repetition`"):
        armsim.Experiment.from_toml("repetition = 2\n")


def test_bad_run_arguments(short_spec):
    e = armsim.Experiment.from_toml(str(short_spec))
    with pytest.raises(ValueError, match="engine = \"mujoco\""):
        e.run(engine="mujoco")
    with pytest.raises(ValueError, match="threads = 0"):
        e.run(threads=0)


def test_ctrl_c_stops_the_run_and_raises_keyboard_interrupt(short_spec, tmp_path):
    long = short_spec.read_text().replace("repetitions = 2", "repetitions = 400").replace(
        'modes = ["none", "nn_fuzzy"]', 'modes = ["none"]')
    e = armsim.Experiment.from_toml(long)
    # Python ignores SIGINT where it started with it ignored (a job put in the background by a
    # non-interactive shell, nohup): install the interpreter's own handler for this test.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            e.run(progress=False, out=tmp_path / "stopped")
    finally:
        timer.join()
        signal.signal(signal.SIGINT, previous)
    # What finished is written, marked incomplete.
    summary = json.loads((tmp_path / "stopped" / "summary.json").read_text())
    assert summary["complete"] is False
