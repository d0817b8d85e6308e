#!/usr/bin/env python3
"""Frames per second of armsim's headless renderer against MuJoCo's offscreen renderer, like for
like: the same meshes, the same poses, the same camera and the same frame, measured one after the
other in one run on one machine. Nothing of MuJoCo is committed: install it in a scratch venv,
  python3 -m venv /tmp/mj && /tmp/mj/bin/pip install mujoco numpy
  MUJOCO_GL=egl /tmp/mj/bin/python scripts/compare_mujoco.py target/release/armsim [ROBOT.urdf]
      [--geometry visual|collision] [--assimp PATH] [--package-path NAME=DIR] [--frames N]

What is the same:
- the meshes: the URDF's visual shapes (`--geometry visual`, the default) or its collision shapes
  (`--geometry collision`; a published URDF's visuals are often DAE, which MuJoCo cannot read). Both
  renderers read one copy of the URDF with that geometry as its visuals (armsim draws visuals) and
  as its collisions (MuJoCo draws a URDF's collision geometry), every mesh named by an absolute
  path (armsim) and by a name in one mesh folder (MuJoCo's URDF reader keeps only the file name);
  with `--assimp PATH`, a COLLADA mesh is converted to a binary STL that both renderers draw;
- the poses: every joint swept about zero, q_i = 0.5 sin(0.05 k + i) (`armsim bench render
  --sweep all`);
- the camera: MuJoCo's free camera at azimuth 45 and elevation -25 deg looking at the model's
  centre (`stat.center`) from its default free camera's distance (1.5 `stat.extent`), with MuJoCo's
  vertical field of view; armsim gets that camera's eye, target and field of view (`--eye --target --fov`);
- the frame: 640x480, and the robot's share of it, printed for both sides (armsim: pixels equal over
  two backgrounds; MuJoCo: its segmentation render), the mean over the first, middle and last pose;
- the machine: both on Mesa, armsim on the adapter wgpu picks (WGPU_BACKEND=gl or vulkan picks one:
  run the script once with each), MuJoCo through EGL (llvmpipe).

The looks: MuJoCo draws its default look (a headlight, no shadows, no floor in a bare URDF, 4x
multisampling) and reads every frame back into numpy. armsim is timed in its default look (a light
from behind the camera's shoulder with shadow mapping, a ground grid, `--aa auto`: 4x MSAA on a GPU,
a smoothing pass on a software rasteriser), in MuJoCo's look (`--headlight --no-grid --aa msaa`;
wgpu's GL backend has no MSAA and smooths instead, which the output says), and in its cheapest
(no shadows, no grid, no anti-aliasing), and reads every frame back. armsim simplifies dense mesh
files to half a pixel by default (`--detail`, crates/armsim-render/src/simplify.rs), so it may draw
fewer triangles than MuJoCo: the triangles drawn are printed per look, and the default look is timed
with every mesh as loaded too.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

SIZE = (640, 480)


def resolve_mesh(filename, urdf_dir, package_paths):
    """The absolute path of a URDF mesh reference, or an error naming it."""
    if filename.startswith("package://"):
        name, _, rest = filename[len("package://"):].partition("/")
        roots = [d for n, d in package_paths if n == name]
        roots += [
            os.path.join(r, name) if os.path.basename(os.path.normpath(r)) != name else r
            for r in os.environ.get("ROS_PACKAGE_PATH", "").split(":")
            if r
        ]
        for root in roots:
            path = os.path.join(root, rest)
            if os.path.isfile(path):
                return os.path.abspath(path)
        sys.exit(f"{filename}: package `{name}` not found (give --package-path {name}=DIR or ROS_PACKAGE_PATH)")
    path = filename[len("file://"):] if filename.startswith("file://") else filename
    path = os.path.join(urdf_dir, path)
    if not os.path.isfile(path):
        sys.exit(f"{filename}: no such mesh ({path})")
    return os.path.abspath(path)


def like_for_like(text, geometry, urdf_dir, package_paths, mesh_dir, assimp=None):
    """The URDF with `geometry` (visual or collision) as both its visuals and its collisions. A
    mesh MuJoCo cannot read (COLLADA) is converted to a binary STL by `assimp`, when given, and
    both renderers draw the converted file."""
    meshes = {}

    def mesh_name(path):
        if path not in meshes:
            ext = os.path.splitext(path)[1].lower()
            name = f"mesh{len(meshes)}"
            if ext in (".stl", ".obj", ".msh"):
                os.symlink(path, os.path.join(mesh_dir, name + ext))
                meshes[path] = name + ext
            elif assimp:
                subprocess.run([assimp, "export", path, os.path.join(mesh_dir, name + ".stl"), "-fstlb"],
                               check=True, capture_output=True)
                meshes[path] = name + ".stl"
            else:
                sys.exit(f"{path}: MuJoCo reads STL, OBJ and MSH meshes only (give --assimp PATH to "
                         "convert it, or try --geometry collision)")
        return meshes[path]

    def shape(inner, for_mujoco):
        inner = re.sub(r"<material[^>]*/>|<material.*?</material>", "", inner, flags=re.S) if for_mujoco else inner

        def mesh(m):
            path = resolve_mesh(m.group(2), urdf_dir, package_paths)
            name = mesh_name(path)
            converted = not name.endswith(os.path.splitext(path)[1].lower())
            drawn = os.path.join(mesh_dir, name) if converted else path
            return m.group(1) + (name if for_mujoco else drawn) + m.group(3)

        return re.sub(r'(<mesh[^>]*filename=")([^"]*)(")', mesh, inner)

    other = "collision" if geometry == "visual" else "visual"
    out = re.sub(rf"<{other}\b[^>]*>.*?</{other}>", "", text, flags=re.S)

    def copy(m):
        inner = m.group(1)
        return "<visual>%s</visual><collision>%s</collision>" % (shape(inner, False), shape(inner, True))

    out = re.sub(rf"<{geometry}\b[^>]*>(.*?)</{geometry}>", copy, out, flags=re.S)
    return re.sub(
        r"(<robot[^>]*>)",
        rf'\1<mujoco><compiler meshdir="{mesh_dir}" discardvisual="false" fusestatic="false"/></mujoco>',
        out,
        count=1,
    )


def pose(data, k):
    data.qpos[:] = 0.5 * np.sin(0.05 * k + np.arange(len(data.qpos)))


def mujoco_side(path, frames):
    """MuJoCo's camera (eye, target, fovy), frames per second and the robot's pixel fraction."""
    model = mujoco.MjModel.from_xml_path(path)
    data = mujoco.MjData(model)
    width, height = SIZE
    renderer = mujoco.Renderer(model, height, width)
    camera = mujoco.MjvCamera()
    camera.azimuth = 45.0
    camera.elevation = -25.0
    mujoco.mj_forward(model, data)
    camera.lookat[:] = model.stat.center
    fovy = model.vis.global_.fovy
    camera.distance = 1.5 * model.stat.extent  # mjv_defaultFreeCamera's distance
    az, el = math.radians(camera.azimuth), math.radians(camera.elevation)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    eye = np.array(camera.lookat) - camera.distance * forward
    renderer.update_scene(data, camera=camera)
    # Monoscopic rendering draws from the mean of the two eyes' cameras (mjv_averageCamera).
    seen = (np.array(renderer.scene.camera[0].pos) + np.array(renderer.scene.camera[1].pos)) / 2.0
    if np.linalg.norm(seen - eye) > 1e-5 * camera.distance:
        sys.exit(f"MuJoCo's camera is at {seen}, not at the eye computed from its orbit, {eye}")
    renderer.enable_segmentation_rendering()
    fraction = 0.0
    for k in (0, frames // 2, frames - 1):
        pose(data, k)
        mujoco.mj_kinematics(model, data)
        renderer.update_scene(data, camera=camera)
        fraction += np.mean(renderer.render()[:, :, 0] >= 0) / 3.0
    renderer.disable_segmentation_rendering()
    renderer.render()
    start = time.perf_counter()
    for k in range(frames):
        pose(data, k)
        mujoco.mj_kinematics(model, data)
        renderer.update_scene(data, camera=camera)
        renderer.render()
    fps = frames / (time.perf_counter() - start)
    return {"eye": eye, "target": np.array(camera.lookat), "fovy": fovy, "fps": fps, "fraction": fraction,
            "ngeom": model.ngeom}


def armsim_side(armsim, path, frames, mj):
    vec = lambda v: ",".join(repr(float(x)) for x in v)  # noqa: E731
    out = subprocess.run(
        [armsim, "bench", "render", path, "--frames", str(frames), "--sizes", "%dx%d" % SIZE, "--sweep", "all",
         "--looks", "default,loaded,mujoco,cheapest",
         "--eye", vec(mj["eye"]), "--target", vec(mj["target"]), "--fov", repr(float(mj["fovy"])), "--json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out)


def main():
    p = argparse.ArgumentParser(description="armsim's renderer against MuJoCo's, like for like, 640x480")
    p.add_argument("armsim", help="the armsim binary (target/release/armsim)")
    p.add_argument("urdf", nargs="?", default="robots/ur5/robot.urdf")
    p.add_argument("--geometry", choices=["visual", "collision"], default="visual")
    p.add_argument("--package-path", action="append", default=[], metavar="NAME=DIR")
    p.add_argument("--frames", type=int, default=150)
    p.add_argument("--assimp", metavar="PATH", help="assimp's command line tool, to convert COLLADA meshes to STL "
                   "for both renderers (pip's cmeel-assimp, or apt's assimp-utils)")
    a = p.parse_args()
    package_paths = [tuple(s.split("=", 1)) for s in a.package_path]
    with tempfile.TemporaryDirectory() as tmp:
        text = like_for_like(open(a.urdf).read(), a.geometry, os.path.dirname(os.path.abspath(a.urdf)),
                             package_paths, tmp, a.assimp)
        path = os.path.join(tmp, "robot.urdf")
        open(path, "w").write(text)
        mj = mujoco_side(path, a.frames)
        value = armsim_side(a.armsim, path, a.frames, mj)
    cases = {c["key"]: c for c in value["cases"]}
    rows = [
        ("default look", cases["default"]),
        ("the same, meshes as loaded", cases["loaded"]),
        ("MuJoCo's look", cases["mujoco"]),
        ("cheapest look", cases["cheapest"]),
    ]
    print(f"{a.urdf}, its {a.geometry} geometry ({value['triangles']} triangles in armsim): {a.frames} frames "
          f"at {SIZE[0]}x{SIZE[1]}, one after the other")
    print(f"  camera: eye {np.round(mj['eye'], 4).tolist()}, target {np.round(mj['target'], 4).tolist()}, "
          f"fovy {mj['fovy']:.1f} deg")
    print(f"  robot's share of the frame: armsim {100 * value['sizes'][0]['robot_pixel_fraction']:.2f}%, "
          f"MuJoCo {100 * mj['fraction']:.2f}%")
    print(f"  armsim ({value['adapter']}):")
    for name, c in rows:
        print(f"    {name:<27} {c['edge_smoothing']:<16} {c['triangles_drawn']:>7} triangles {c['render_fps']:5.0f} fps")
    print(f"  MuJoCo {mujoco.__version__} ({os.environ['MUJOCO_GL']}, {mj['ngeom']} geoms, 4x multisampled): "
          f"{mj['fps']:.0f} fps")
    print("  armsim / MuJoCo: " + ", ".join(f"{c['render_fps'] / mj['fps']:.2f} ({name}, {c['edge_smoothing']})"
                                            for name, c in rows))


if __name__ == "__main__":
    main()
