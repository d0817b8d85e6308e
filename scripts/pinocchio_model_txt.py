#!/usr/bin/env python3
"""Writes a URDF's Pinocchio model as text for scripts/bench_pinocchio.cpp (the PyPI wheel ships no
urdfdom headers, and a model saved by the Python bindings does not load in a separately compiled
program): one line per joint, `TYPE PARENT R(9, row-major) p(3) mass lever(3) I(6: xx xy yy xz yz zz)`,
TYPE one of RX RY RZ or `RU ax ay az` (a revolute joint about an unaligned axis).
  /tmp/pinenv/bin/python scripts/pinocchio_model_txt.py robots/ur5/robot.urdf > /tmp/ur5.txt
"""
import sys

import pinocchio as pin

model = pin.buildModelFromUrdf(sys.argv[1])
for j in range(1, model.njoints):
    jm = model.joints[j]
    name = jm.shortname()
    kind = {"JointModelRX": "RX", "JointModelRY": "RY", "JointModelRZ": "RZ"}.get(name)
    if kind is None:
        if name != "JointModelRevoluteUnaligned":
            sys.exit(f"joint {model.names[j]}: {name} is not written by this script")
        kind = "RU " + " ".join(repr(float(a)) for a in jm.extract().axis)
    x = model.jointPlacements[j]
    inertia = model.inertias[j]
    i = inertia.inertia
    fields = [kind, str(model.parents[j])]
    fields += [repr(float(v)) for v in x.rotation.flatten()] + [repr(float(v)) for v in x.translation]
    fields += [repr(float(inertia.mass))] + [repr(float(v)) for v in inertia.lever]
    fields += [repr(float(v)) for v in (i[0, 0], i[0, 1], i[1, 1], i[0, 2], i[1, 2], i[2, 2])]
    print(" ".join(fields))
