"""Robot and dynamics: shapes, invariants of the algorithms, and bad input named."""

import numpy as np
import pytest

import armsim

Q = np.array([0.1, -0.5, 0.7, 0.2, 0.3, 0.4])


@pytest.fixture(scope="module")
def ur5(root):
    return armsim.Robot.load(root / "robots" / "ur5")


def test_joints_links_and_shapes(ur5):
    assert ur5.dof == 6
    assert [j["name"] for j in ur5.joints][:2] == ["shoulder_pan_joint", "shoulder_lift_joint"]
    assert ur5.end_effector in ur5.links
    assert ur5.fk(Q).shape == (4, 4)
    assert ur5.jacobian(Q).shape == (6, 6)
    assert ur5.crba(Q).shape == (6, 6)
    for a in (ur5.rnea(Q, Q, Q), ur5.gravity(Q), ur5.aba(Q, Q, Q)):
        assert a.shape == (6,) and a.dtype == np.float64
    # Lists work as well as arrays.
    np.testing.assert_array_equal(ur5.gravity(list(Q)), ur5.gravity(Q))


def test_the_algorithms_agree_with_each_other(ur5):
    """ABA inverts RNEA; RNEA at rest is gravity; M is symmetric positive definite and is RNEA's
    response to a unit acceleration without gravity; the Jacobian is FK's derivative."""
    qd = np.linspace(-0.5, 0.5, 6)
    qdd = np.linspace(1.0, -1.0, 6)
    tau = ur5.rnea(Q, qd, qdd)
    np.testing.assert_allclose(ur5.aba(Q, qd, tau), qdd, atol=1e-9)
    np.testing.assert_allclose(ur5.rnea(Q, np.zeros(6), np.zeros(6)), ur5.gravity(Q), atol=1e-12)
    m = ur5.crba(Q)
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    zero_g = [0.0, 0.0, 0.0]
    for k in range(6):
        e = np.zeros(6)
        e[k] = 1.0
        np.testing.assert_allclose(ur5.rnea(Q, np.zeros(6), e, gravity=zero_g), m[:, k], atol=1e-9)
    # Central differences of the end effector's position: error O(h²) ≈ 1e-10 m per rad.
    h = 1e-5
    jac = ur5.jacobian(Q)
    for k in range(6):
        dq = np.zeros(6)
        dq[k] = h
        dp = (ur5.fk(Q + dq)[:3, 3] - ur5.fk(Q - dq)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(dp, jac[:3, k], atol=1e-8)
    # Gravity scales with g.
    np.testing.assert_allclose(ur5.gravity(Q, gravity=[0, 0, -2 * 9.81]), 2 * ur5.gravity(Q), atol=1e-9)


def test_bad_input_raises_naming_it(ur5, root):
    with pytest.raises(ValueError, match="q has 2 values: expected 6"):
        ur5.fk([0.0, 1.0])
    with pytest.raises(ValueError, match=r"qd\[4\] = NaN"):
        ur5.rnea(Q, [0, 0, 0, 0, float("nan"), 0], Q)
    with pytest.raises(ValueError, match="link `nope`"):
        ur5.jacobian(Q, link="nope")
    with pytest.raises(ValueError, match="gravity has 2 values"):
        ur5.gravity(Q, gravity=[0, 1])
    with pytest.raises(ValueError, match="q: expected a sequence"):
        ur5.fk("abc")
    with pytest.raises(armsim.ArmsimError, match="no such folder or file"):
        armsim.Robot.load(root / "robots" / "no_such_robot")


def test_a_panic_inside_rust_is_an_exception_not_a_crash():
    from armsim import _native

    with pytest.raises(BaseException, match="deliberate panic") as info:
        _native._panic_for_test()
    assert type(info.value).__name__ == "PanicException"
    # The interpreter goes on.
    assert armsim.__version__
