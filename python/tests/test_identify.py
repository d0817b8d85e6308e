"""armsim.identify and armsim.synthesize_log: the CLI's identification, its file byte for byte."""

import subprocess

import pytest

import armsim


@pytest.fixture(scope="module")
def bench_log(root, tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "paper.csv"
    r = armsim.synthesize_log(root / "assets/actuators/paper.toml", out)
    assert r["rows"] > 1000 and r["duration_s"] > 10 and out.exists()
    return out


def test_plateaus_give_the_clis_file_and_figures(bench_log, armsim_bin, tmp_path):
    cli_out = tmp_path / "cli.actuator.toml"
    subprocess.run([armsim_bin, "identify", str(bench_log), "--out", str(cli_out)], check=True, capture_output=True)
    py_out = tmp_path / "py.actuator.toml"
    found = armsim.identify(bench_log, out=py_out)
    assert found["method"] == "plateaus" and found["plateaus"] > 20
    assert py_out.read_text() == found["actuator_toml"]
    assert found["actuator_toml"] == cli_out.read_text()
    friction = found["actuator"]["drive"]["friction"]
    assert friction["dry_pos"] == found["pos"]["dry"] and friction["dry_neg"] == found["neg"]["dry"]
    # The paper's law is what was synthesized (Gomes-Rosa's f+ 0.177649, f- -0.173692 N·m): the fit
    # finds it within 1% (the log's 1% torque noise averages down over each plateau).
    assert abs(found["pos"]["dry"] / 0.177649 - 1) < 0.01, found["pos"]
    assert abs(found["neg"]["dry"] / -0.173692 - 1) < 0.01, found["neg"]
    assert found["velocity_limit"] > 0 and found["stiction_torque"] > 0
    with pytest.raises(armsim.ArmsimError, match="already exists"):
        armsim.identify(bench_log, out=py_out)


def test_the_dynamic_method_gives_the_clis_file(bench_log, armsim_bin, root, tmp_path):
    drive = root / "assets/actuators/paper.toml"
    cli_out = tmp_path / "cli.toml"
    subprocess.run(
        [armsim_bin, "identify", str(bench_log), "--method", "dynamic", "--drive", str(drive), "--out", str(cli_out)],
        check=True,
        capture_output=True,
    )
    found = armsim.identify(bench_log, method="dynamic", drive=drive)
    assert found["out"] is None and found["pos"]["samples"] > 0
    assert found["actuator_toml"] == cli_out.read_text()


def test_bad_identify_input_is_named(bench_log, tmp_path):
    with pytest.raises(ValueError, match="method"):
        armsim.identify(bench_log, method="magic")
    with pytest.raises(ValueError, match="window = -1"):
        armsim.identify(bench_log, window=-1.0)
    with pytest.raises(ValueError, match="needs drive"):
        armsim.identify(bench_log, method="dynamic")
    with pytest.raises(armsim.ArmsimError, match="nowhere.csv"):
        armsim.identify(tmp_path / "nowhere.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,motor_torque_Nm,rotor_velocity_rad_s\n0,1,nan\n")
    with pytest.raises(armsim.ArmsimError, match="bad.csv:2"):
        armsim.identify(bad)
    with pytest.raises(ValueError, match="torque_noise"):
        armsim.synthesize_log(bench_log, tmp_path / "x.csv", torque_noise=2.0)
