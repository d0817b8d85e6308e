"""Snapshots as arrays and videos from Python: the same pixels as `armsim snapshot`."""

import struct
import subprocess
import zlib

import numpy as np
import pytest

import armsim


def read_png(path):
    """An 8-bit RGBA, non-interlaced PNG (what armsim writes) as an (H, W, 4) array."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", body[:10])
            assert (depth, color) == (8, 6), "expected 8-bit RGBA"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * 4
    out = np.zeros((height, stride), np.int32)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        prev = out[y - 1] if y else np.zeros(stride, np.int32)
        if f == 0:
            out[y] = line
        elif f == 2:
            out[y] = (line + prev) % 256
        else:  # 1 (sub), 3 (average), 4 (Paeth) depend on the pixel to the left: byte by byte
            row = np.zeros(stride, np.int32)
            for x in range(stride):
                a = row[x - 4] if x >= 4 else 0
                b, c = prev[x], (prev[x - 4] if x >= 4 else 0)
                if f == 1:
                    pred = a
                elif f == 3:
                    pred = (a + b) // 2
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                row[x] = (line[x] + pred) % 256
            out[y] = row
    return out.astype(np.uint8).reshape(height, width, 4)


@pytest.fixture(scope="module")
def ur5(root):
    return armsim.Robot.load(root / "robots/ur5")


def test_a_snapshot_is_the_clis_image(ur5, root, armsim_bin, tmp_path):
    q = np.array([0.3, -1.0, 1.2, 0.0, 0.5, 0.0])
    cam = armsim.Camera(azimuth=60.0, elevation=20.0)
    img = ur5.snapshot(q, size=(160, 120), camera=cam, antialias="off")
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 5, "an image with the robot in it is not one colour"
    png = tmp_path / "cli.png"
    args = [f"--q={j['name']}={float(v)!r}" for j, v in zip(ur5.joints, q)]
    subprocess.run(
        [armsim_bin, "snapshot", str(root / "robots/ur5"), *args, "--size", "160x120", "--azimuth", "60",
         "--elevation", "20", "--aa", "off", "--out", str(png)],
        check=True,
        capture_output=True,
    )
    assert np.array_equal(read_png(png)[:, :, :3], img)
    other = ur5.snapshot(np.zeros(6), size=(160, 120), camera=cam, antialias="off")
    assert not np.array_equal(other, img), "another pose is another image"


def test_a_run_gives_snapshots_and_a_video(short_spec, tmp_path):
    run = armsim.Experiment.from_toml(str(short_spec)).run(progress=False)
    end = run.snapshot(mode="nn_fuzzy", size=(96, 64))
    start = run.snapshot(0.0, mode="none", repetition=1, size=(96, 64), ghost=False)
    assert end.shape == start.shape == (64, 96, 3)
    out = tmp_path / "run.mp4"
    stats = run.render(out, mode="nn_fuzzy", fps=10.0, size=(96, 64), speed=4.0)
    # 4 s of recording at 4x and 10 fps: round(4 * 10 / 4) = 10 frames.
    assert stats["frames"] == 10 and out.stat().st_size == stats["bytes"] > 0
    assert out.read_bytes()[4:8] == b"ftyp"
    with pytest.raises(armsim.ArmsimError, match="exists"):
        run.render(out, size=(96, 64))


def test_bad_render_input_is_named(ur5, short_spec):
    with pytest.raises(armsim.ArmsimError, match="elevation"):
        armsim.Camera(elevation=120.0)
    with pytest.raises(armsim.ArmsimError, match="size"):
        ur5.snapshot(size=(0, 10))
    with pytest.raises(ValueError, match="antialias"):
        ur5.snapshot(antialias="blurry")
    with pytest.raises(ValueError, match="q has 2 values"):
        ur5.snapshot([0.0, 1.0])
    run = armsim.Experiment.from_toml(str(short_spec)).run(progress=False)
    with pytest.raises(ValueError, match="mode"):
        run.snapshot(mode="pid")
    with pytest.raises(ValueError, match="t = NaN"):
        run.snapshot(float("nan"))


def test_a_headlight_is_the_clis_and_draws_no_shadows(ur5, root, armsim_bin, tmp_path):
    q = np.array([0.3, -1.0, 1.2, 0.0, 0.5, 0.0])
    cam = armsim.Camera(azimuth=60.0, elevation=20.0)
    head = ur5.snapshot(q, size=(160, 120), camera=cam, headlight=True, antialias="off")
    png = tmp_path / "head.png"
    args = [f"--q={j['name']}={float(v)!r}" for j, v in zip(ur5.joints, q)]
    subprocess.run(
        [armsim_bin, "snapshot", str(root / "robots/ur5"), *args, "--size", "160x120", "--azimuth", "60",
         "--elevation", "20", "--headlight", "--aa", "off", "--out", str(png)],
        check=True,
        capture_output=True,
    )
    assert np.array_equal(read_png(png)[:, :, :3], head)
    unshadowed = ur5.snapshot(q, size=(160, 120), camera=cam, shadows=False, headlight=True, antialias="off")
    assert np.array_equal(unshadowed, head), "a headlight draws no shadows"
    sun = ur5.snapshot(q, size=(160, 120), camera=cam, antialias="off")
    assert not np.array_equal(sun, head), "the headlight lights the robot otherwise"
