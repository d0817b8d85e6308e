"""armsim's dynamics against Pinocchio (PyPI `pin`) on the bundled robots, through the Python API.

Pinocchio is installed beside armsim by crates/armsim-cli/tests/python.rs (a scratch venv under
target/; nothing of it is committed); outside that run the test skips where it is missing.

Tolerance: both sides evaluate the same rigid-body algorithms in float64, so they differ by rounding
alone. Over 20 random states, a chain of 6 joints accumulates at most a few hundred ulps of the
largest term (scripts/compare_pinocchio.py measures 4e-16 to 7e-16 normwise on these robots), so
a normwise relative difference above 1e-12 is a real disagreement, not rounding.
"""

import os

import numpy as np
import pytest

import armsim

if os.environ.get("ARMSIM_REQUIRE_PINOCCHIO"):
    import pinocchio as pin
else:
    pin = pytest.importorskip("pinocchio")

TOLERANCE = 1e-12


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1e-12, np.max(np.abs(b))))


@pytest.mark.parametrize("robot_dir", ["ur5", "puma560"])
def test_dynamics_match_pinocchio(root, robot_dir):
    urdf = root / "robots" / robot_dir / "robot.urdf"
    robot = armsim.Robot.load(urdf)
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    names = [j["name"] for j in robot.joints]
    # Pinocchio's coordinates in armsim's joint order (revolute joints: nq = nv = 1 here).
    index = [model.joints[model.getJointId(n)].idx_q for n in names]
    assert all(model.joints[model.getJointId(n)].nq == 1 for n in names), "a joint Pinocchio reads otherwise"
    assert model.nv == robot.dof
    rng = np.random.default_rng(7)
    worst = {}

    def pinv(x):
        out = np.zeros(model.nv)
        out[index] = x
        return out

    def ours(x):
        return np.asarray(x)[index]

    for _ in range(20):
        q = np.array([rng.uniform(max(j["lower"], -3), min(j["upper"], 3)) for j in robot.joints])
        qd, qdd, tau = rng.uniform(-2, 2, robot.dof), rng.uniform(-5, 5, robot.dof), rng.uniform(-5, 5, robot.dof)
        pq, pqd, pqdd, ptau = pinv(q), pinv(qd), pinv(qdd), pinv(tau)
        checks = {
            "gravity": (robot.gravity(q), ours(pin.computeGeneralizedGravity(model, data, pq))),
            "rnea": (robot.rnea(q, qd, qdd), ours(pin.rnea(model, data, pq, pqd, pqdd))),
            "aba": (robot.aba(q, qd, tau), ours(pin.aba(model, data, pq, pqd, ptau))),
        }
        m = pin.crba(model, data, pq)
        m = np.triu(m) + np.triu(m, 1).T
        checks["crba"] = (robot.crba(q), m[np.ix_(index, index)])
        pin.forwardKinematics(model, data, pq)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, pq)
        for link in robot.links:
            if not model.existFrame(link, pin.BODY):
                continue
            fid = model.getFrameId(link, pin.BODY)
            pose = data.oMf[fid]
            expected = np.eye(4)
            expected[:3, :3], expected[:3, 3] = pose.rotation, pose.translation
            checks[f"fk {link}"] = (robot.fk(q, link), expected)
            jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            checks[f"jacobian {link}"] = (robot.jacobian(q, link), jac[:, index])
        for name, (a, b) in checks.items():
            assert np.shape(a) == np.shape(b), name
            worst[name] = max(worst.get(name, 0.0), rel(a, b))
    bad = {k: v for k, v in worst.items() if v > TOLERANCE}
    assert not bad, f"{robot_dir}: over {TOLERANCE}: {bad}"
    assert any(k.startswith("jacobian") for k in worst) and any(k.startswith("fk") for k in worst)
