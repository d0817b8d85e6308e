#!/usr/bin/env python3
"""Checks `armsim dynamics` against Pinocchio (PyPI package `pin`) on URDFs, and prints the worst
normwise relative differences. Nothing of Pinocchio is committed: install it in a scratch venv,
  python3 -m venv /tmp/pinenv && /tmp/pinenv/bin/pip install pin example-robot-data
  /tmp/pinenv/bin/python scripts/compare_pinocchio.py target/release/armsim ROBOT.urdf[=PKG_NAME=PKG_DIR] ...
"""
import json
import subprocess
import sys
import tempfile

import numpy as np
import pinocchio as pin


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1e-12, np.max(np.abs(b))))


def compare(armsim, spec, count=20, seed=3):
    parts = spec.split("=", 1)
    urdf = parts[0]
    pkg = ["--package-path", parts[1]] if len(parts) > 1 else []
    # mimic=True: a <mimic> follower is no degree of freedom (JointModelMimic, nq = 0), as in armsim.
    try:
        model = pin.buildModelFromUrdf(urdf, mimic=True)
    except ValueError as e:  # e.g. a mimic of a joint that is not in the file (armsim: independent)
        return {"urdf": urdf, "error": f"pinocchio: {e}"}
    data = model.createData()
    rng = np.random.default_rng(seed)
    names = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nq > 0]
    has_mimic = len(names) < model.njoints - 1
    states, pin_states = [], []
    for _ in range(count):
        theta = rng.uniform(-2.5, 2.5, model.nv)
        for j in range(1, model.njoints):
            jm = model.joints[j]
            lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
            if jm.nq == 1 and np.isfinite(lo) and np.isfinite(hi) and hi > lo:
                theta[jm.idx_v] = rng.uniform(lo, hi)
        q = pin.neutral(model)
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nq == 0:
                continue  # a mimic follower: its leader's coordinate moves it
            if jm.nq == 2:
                q[jm.idx_q], q[jm.idx_q + 1] = np.cos(theta[jm.idx_v]), np.sin(theta[jm.idx_v])
            else:
                q[jm.idx_q] = theta[jm.idx_v]
        qd = rng.uniform(-2, 2, model.nv)
        qdd = rng.uniform(-5, 5, model.nv)
        tau = rng.uniform(-5, 5, model.nv)
        states.append({"q": theta.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau": tau.tolist()})
        pin_states.append((q, qd, qdd, tau))
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump({"joint_names": names, "states": states}, f)
        path = f.name
    out = subprocess.run([armsim, "dynamics", urdf, "--states", path] + pkg, capture_output=True, text=True)
    if out.returncode != 0:
        return {"urdf": urdf, "error": out.stderr.strip()}
    ours = json.loads(out.stdout)
    worst = {k: 0.0 for k in ["gravity", "rnea", "nle", "aba", "mass_matrix", "fk", "kinetic_energy", "potential_energy"]}
    for s, (q, qd, qdd, tau) in zip(ours["states"], pin_states):
        worst["gravity"] = max(worst["gravity"], rel(s["gravity"], pin.computeGeneralizedGravity(model, data, q)))
        worst["rnea"] = max(worst["rnea"], rel(s["rnea"], pin.rnea(model, data, q, qd, qdd)))
        worst["nle"] = max(worst["nle"], rel(s["nle"], pin.nonLinearEffects(model, data, q, qd)))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        if has_mimic:
            # Pinocchio 4.1's CRBA disagrees with its own RNEA where a mimicked joint is prismatic
            # and unaligned (tests/fixtures/mimic_arm's fingers: a yaw-finger term of up to 3e-2 that
            # RNEA's columns do not have): M from RNEA's columns, M e_i = rnea(q, 0, e_i) - g(q).
            g = pin.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv))
            from_rnea = np.column_stack([pin.rnea(model, data, q, np.zeros(model.nv), e) - g for e in np.eye(model.nv)])
            worst["pin_crba_vs_own_rnea"] = max(worst.get("pin_crba_vs_own_rnea", 0.0), rel(M, from_rnea))
            M = from_rnea  # Pinocchio's ABA refuses mimic joints: M⁻¹ (τ − h) from its CRBA and NLE
            aba_ref = np.linalg.solve(M, tau - pin.nonLinearEffects(model, data, q, qd))
        else:
            aba_ref = pin.aba(model, data, q, qd, tau)
        worst["aba"] = max(worst["aba"], rel(s["aba"], aba_ref))
        worst["mass_matrix"] = max(worst["mass_matrix"], rel(s["mass_matrix"], M))
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        for link, pose in s["fk"].items():
            if model.existFrame(link, pin.BODY):
                oMf = data.oMf[model.getFrameId(link, pin.BODY)]
                worst["fk"] = max(worst["fk"], rel(pose["p"], oMf.translation), rel(pose["R"], oMf.rotation))
        if has_mimic:  # Pinocchio's energies refuse mimic joints: ½ q̇ᵀ M q̇ and −m g·c from its CRBA and CoM
            ke = 0.5 * qd @ M @ qd
            pe = -sum(model.inertias[j].mass * float(model.gravity.linear @ (data.oMi[j] * model.inertias[j].lever))
                      for j in range(1, model.njoints))
        else:
            ke = pin.computeKineticEnergy(model, data, q, qd)
            pe = pin.computePotentialEnergy(model, data, q)
        worst["kinetic_energy"] = max(worst["kinetic_energy"], abs(s["kinetic_energy"] - ke) / max(1.0, abs(ke)))
        worst["potential_energy"] = max(worst["potential_energy"], abs(s["potential_energy"] - pe) / max(1.0, abs(pe)))
    return {"urdf": urdf.split("/")[-1], "dof": model.nv, "states": count, "max_rel": worst}


if __name__ == "__main__":
    armsim = sys.argv[1]
    for spec in sys.argv[2:]:
        print(json.dumps(compare(armsim, spec)))
