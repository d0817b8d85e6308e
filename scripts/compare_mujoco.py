#!/usr/bin/env python3
"""Frames per second of armsim's headless renderer against MuJoCo's offscreen renderer on the same
robot, at 640x480, measured one after the other in one run. Nothing of MuJoCo is committed: install it
in a scratch venv,
  python3 -m venv /tmp/mj && /tmp/mj/bin/pip install mujoco numpy
  MUJOCO_GL=egl /tmp/mj/bin/python scripts/compare_mujoco.py target/release/armsim [ROBOT.urdf] [--frames N]

What is the same: the URDF's visual shapes (MuJoCo renders a URDF's collision geometry, so the script
hands it a copy whose collisions are the visuals), the 640x480 frame, the poses (joint angles swept
sinusoidally), a camera at azimuth 45 and elevation 25 degrees framing the bounding sphere with a 10%
margin, and the machine (both on Mesa: armsim on the adapter it picks, MuJoCo through EGL).
What differs: the looks. armsim draws its default look (a directional light with shadow mapping, a
ground grid, and `--aa auto`: 4x MSAA on a GPU, a CPU smoothing pass on a software rasteriser) and
reads every frame back; it is also timed with 4x MSAA (`--aa msaa`, lavapipe; GL has none). MuJoCo draws
its default look (a headlight, no shadows or floor in a bare URDF, 4x multisampling by default) and
reads every frame back into numpy. armsim also tessellates primitives its own way. The script also
times armsim's cheapest look (no shadows, no grid, one sample) for the like-for-like comparison.
WGPU_BACKEND=gl (or vulkan) picks armsim's backend: run it once with each.
"""
import json
import math
import os
import re
import subprocess
import time

os.environ.setdefault("MUJOCO_GL", "egl")
import mujoco  # noqa: E402
import numpy as np  # noqa: E402


def visuals_as_collisions(text):
    """The URDF with its collisions replaced by its visuals (materials dropped inside them)."""
    out = re.sub(r"<collision>.*?</collision>", "", text, flags=re.S)

    def copy(m):
        inner = m.group(1)
        bare = re.sub(r"<material[^>]*/>|<material.*?</material>", "", inner, flags=re.S)
        return "<visual>%s</visual><collision>%s</collision>" % (inner, bare)

    out = re.sub(r"<visual>(.*?)</visual>", copy, out, flags=re.S)
    return re.sub(
        r"(<robot[^>]*>)",
        r'\1<mujoco><compiler discardvisual="false" fusestatic="false"/></mujoco>',
        out,
        count=1,
    )


def mujoco_fps(urdf_text, frames, width=640, height=480):
    model = mujoco.MjModel.from_xml_string(visuals_as_collisions(urdf_text))
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height, width)
    camera = mujoco.MjvCamera()
    camera.azimuth = 45.0
    camera.elevation = -25.0
    mujoco.mj_forward(model, data)
    camera.lookat[:] = model.stat.center
    fovy = model.vis.global_.fovy
    camera.distance = 1.1 * model.stat.extent / math.sin(math.radians(fovy) / 2.0)
    renderer.update_scene(data, camera=camera)
    renderer.render()
    start = time.perf_counter()
    for k in range(frames):
        data.qpos[:] = 0.5 * np.sin(0.05 * k + np.arange(model.nq))
        mujoco.mj_kinematics(model, data)
        renderer.update_scene(data, camera=camera)
        renderer.render()
    return frames / (time.perf_counter() - start), model.ngeom


def armsim_fps(armsim, urdf, frames):
    out = subprocess.run(
        [armsim, "bench", "render", urdf, "--frames", str(frames), "--json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    value = json.loads(out)
    cases = {(c["size"], c["look"]): c for c in value["cases"]}
    return value["adapter"], cases


def main():
    import argparse

    p = argparse.ArgumentParser(description="armsim's renderer against MuJoCo's, 640x480")
    p.add_argument("armsim", help="the armsim binary (target/release/armsim)")
    p.add_argument("urdf", nargs="?", default="robots/ur5/robot.urdf")
    p.add_argument("--frames", type=int, default=150)
    a = p.parse_args()
    text = open(a.urdf).read()
    adapter, cases = armsim_fps(a.armsim, a.urdf, a.frames)
    mj, ngeom = mujoco_fps(text, a.frames)
    default = cases[("640x480", "default (shadows, grid, --aa auto)")]
    msaa = cases[("640x480", "shadows, grid, --aa msaa")]
    cheap = cases[("640x480", "no shadows, no grid, --aa off")]
    print(f"{a.urdf}: {a.frames} frames at 640x480, one after the other")
    print(f"  armsim ({adapter}):")
    for name, c in [("default look", default), ("--aa msaa", msaa), ("no shadows/grid/AA", cheap)]:
        print(f"    {name:<20} {c['edge_smoothing']:<16} {c['render_fps']:5.0f} fps")
    print(f"  MuJoCo {mujoco.__version__} ({os.environ['MUJOCO_GL']}, {ngeom} geoms, 4x multisampled): {mj:.0f} fps")
    print(
        f"  armsim / MuJoCo: {default['render_fps'] / mj:.2f} (default look, {default['edge_smoothing']}), "
        f"{msaa['render_fps'] / mj:.2f} (--aa msaa, {msaa['edge_smoothing']}), "
        f"{cheap['render_fps'] / mj:.2f} (cheapest look)"
    )


if __name__ == "__main__":
    main()
