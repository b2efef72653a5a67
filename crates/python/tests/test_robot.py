"""tomp.Robot: the algorithms against each other and against the Rust CLI, and its errors."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import tomp

RNG = np.random.default_rng(7)


@pytest.fixture()
def robot(urdf):
    return tomp.Robot.from_urdf(urdf)


def random_states(robot, k):
    lo, hi = robot.lower, robot.upper
    q = lo + (hi - lo) * RNG.random((k, robot.nv))
    qd = RNG.uniform(-2.0, 2.0, (k, robot.nv))
    qdd = RNG.uniform(-10.0, 10.0, (k, robot.nv))
    return q, qd, qdd


def test_rnea_is_identical_to_the_rust_cli(robot, urdf, cli):
    q, qd, qdd = random_states(robot, 5)
    robot.set_payload(2.5, com=[0.01, 0.0, 0.05])
    stdin = "\n".join(",".join(repr(float(v)) for v in np.r_[a, b, c]) for a, b, c in zip(q, qd, qdd))
    res = subprocess.run(
        [str(cli), "inverse-dynamics", "--urdf", str(urdf), "--payload-mass", "2.5",
         "--payload-com", "0.01,0,0.05"],
        input=stdin, capture_output=True, text=True, check=True,
    )
    rust = np.array([[float(v) for v in line.split(",")] for line in res.stdout.split()])
    assert np.array_equal(robot.rnea(q, qd, qdd), rust)


def test_algorithms_agree(robot):
    q, qd, qdd = random_states(robot, 8)
    robot.set_payload(1.5, com=[0.0, 0.02, 0.04], inertia=np.diag([1e-3, 2e-3, 3e-3]))
    tau = robot.rnea(q, qd, qdd)
    assert tau.shape == (8, 6)
    # aba inverts rnea.
    np.testing.assert_allclose(robot.aba(q, qd, tau), qdd, rtol=0, atol=1e-8)
    # A batch is the rows one by one.
    for i in range(8):
        assert np.array_equal(robot.rnea(q[i], qd[i], qdd[i]), tau[i])
    # CRBA: column j of M(q) is rnea(q, 0, e_j) - g(q) (friction is zero at rest).
    m = robot.crba(q)
    assert m.shape == (8, 6, 6)
    g = robot.gravity(q[0])
    np.testing.assert_array_equal(g, robot.rnea(q[0], np.zeros(6), np.zeros(6)))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        col = robot.rnea(q[0], np.zeros(6), e) - g
        np.testing.assert_allclose(m[0][:, j], col, rtol=0, atol=1e-10 * np.abs(m[0]).max())
    np.testing.assert_allclose(m[0], m[0].T, rtol=0, atol=0)
    # Payload torque is linear in the mass at rest.
    robot.set_payload(0.0)
    g0 = robot.gravity(q)
    robot.set_payload(2.0)
    g2 = robot.gravity(q)
    robot.set_payload(4.0)
    g4 = robot.gravity(q)
    np.testing.assert_allclose(g4 - g0, 2.0 * (g2 - g0), rtol=1e-12, atol=1e-12)
    assert robot.payload.mass == 4.0


def test_kinematics_round_trip(robot):
    q, _, _ = random_states(robot, 6)
    poses = robot.forward_kinematics(q)
    assert poses.shape == (6, 4, 4)
    np.testing.assert_allclose(poses[:, 3], np.tile([0, 0, 0, 1.0], (6, 1)))
    for qi, pose in zip(q, poses):
        sols = [robot.ik(pose, c, reference=qi) for c in range(8)]
        found = [s for s in sols if s is not None]
        assert found
        best = min(found, key=lambda s: np.abs(s - qi).max())
        np.testing.assert_allclose(best, qi, rtol=0, atol=1e-8)
        np.testing.assert_allclose(robot.forward_kinematics(best), pose, rtol=0, atol=1e-10)
    j = robot.jacobian(q[0])
    assert j.shape == (6, 6)
    # The Jacobian's linear rows against a finite difference of the tool position.
    h = 1e-6
    for c in range(6):
        dq = np.zeros(6)
        dq[c] = h
        fd = (robot.forward_kinematics(q[0] + dq)[:3, 3] - robot.forward_kinematics(q[0] - dq)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(j[:3, c], fd, rtol=0, atol=1e-7)


def test_ik_configuration_names(robot):
    q = np.array([0.3, 0.2, -0.4, 0.5, 0.6, -0.7])
    pose = robot.forward_kinematics(q)
    got = robot.ik(pose, "front-up-noflip")
    assert got is not None
    np.testing.assert_allclose(got, q, atol=1e-9)
    assert np.array_equal(robot.ik(pose, "Front, Up, NoFlip"), got)
    with pytest.raises(ValueError, match="shoulder-elbow-wrist"):
        robot.ik(pose, "left-up-noflip")
    with pytest.raises(ValueError, match="not a rotation"):
        robot.ik(np.diag([2.0, 1.0, 1.0, 1.0]), 0)
    far = pose.copy()
    far[:3, 3] = [10.0, 0.0, 0.0]
    assert robot.ik(far, 0) is None


def test_properties(robot):
    assert robot.nv == robot.nq == 6
    assert robot.name == "irb1100_4_058"
    assert len(robot.joint_names) == 6
    lim = robot.limits
    assert set(lim) == {"lower", "upper", "velocity", "effort"}
    assert np.all(lim["lower"] < lim["upper"]) and np.all(lim["effort"] > 0)
    assert robot.friction == "exact"
    robot.set_friction("smooth", 0.05)
    assert robot.friction == "smooth(0.05)"
    c = robot.copy()
    c.set_payload(3.0)
    assert robot.payload.mass == 0.0 and c.payload.mass == 3.0


def test_errors(robot, tmp_path):
    z = np.zeros(6)
    with pytest.raises(ValueError, match=r"shape \(6,\) or \(K, 6\)"):
        robot.rnea(np.zeros(5), z, z)
    with pytest.raises(ValueError, match="rows"):
        robot.rnea(np.zeros((2, 6)), z, z)
    with pytest.raises(ValueError, match=r"qd\[3\] is not finite"):
        robot.rnea(z, np.where(np.arange(6) == 3, np.nan, 0.0), z)
    with pytest.raises(ValueError):
        robot.rnea(["a"] * 6, z, z)
    with pytest.raises(ValueError, match="mass"):
        robot.set_payload(-1.0)
    with pytest.raises(ValueError, match="payload"):
        robot.set_payload(1.0, inertia=-np.eye(3))
    with pytest.raises(ValueError, match="friction"):
        robot.set_friction("viscous")
    with pytest.raises(FileNotFoundError, match="nowhere.urdf"):
        tomp.Robot.from_urdf(tmp_path / "nowhere.urdf")
    with pytest.raises(ValueError, match="malformed XML"):
        tomp.Robot.from_urdf_string("<robot")
    with pytest.raises(ValueError, match="unknown link"):
        tomp.Robot.from_urdf(robot_urdf(), tip="no_such_link")


def robot_urdf():
    from conftest import URDF

    return URDF


def test_ik_of_a_non_opw_arm_is_a_value_error():
    from conftest import ROOT

    ur = tomp.Robot.from_urdf(ROOT / "fixtures" / "robots" / "ur5e.urdf")
    pose = ur.forward_kinematics(np.zeros(ur.nv))
    with pytest.raises(ValueError, match="ortho-parallel"):
        ur.ik(pose, 0)


def pose_error(a, b):
    """Largest entry of the difference of two 4x4 poses."""
    return float(np.abs(np.asarray(a) - np.asarray(b)).max())


def test_ur_ik_of_the_ur5e():
    from conftest import ROOT

    ur = tomp.Robot.from_urdf(ROOT / "fixtures" / "robots" / "ur5e.urdf")
    rng = np.random.default_rng(11)
    solved = 0
    for _ in range(8):
        q = rng.uniform(-2.5, 2.5, ur.nv)
        pose = ur.forward_kinematics(q)
        sols = [ur.ik(pose, c, reference=q, kind="ur") for c in range(8)]
        found = [s for s in sols if s is not None]
        assert found
        for s in found:
            assert pose_error(ur.forward_kinematics(s), pose) < 1e-9
        best = min(found, key=lambda s: np.abs(s - q).max())
        np.testing.assert_allclose(best, q, rtol=0, atol=1e-8)
        solved += len(found)
    assert solved >= 8
    # The configuration by name, the kind case-insensitive; out of reach is None.
    q = np.array([0.3, -1.2, 1.4, -1.5, -1.4, 0.4])
    pose = ur.forward_kinematics(q)
    named = ur.ik(pose, ur_config_name(ur, pose, q), kind="UR")
    assert named is not None and pose_error(ur.forward_kinematics(named), pose) < 1e-9
    far = pose.copy()
    far[:3, 3] = [5.0, 0.0, 0.0]
    assert all(ur.ik(far, c, kind="ur") is None for c in range(8))
    # The IRB 1100 is not UR-shaped; the UR5e is not OPW.
    irb = tomp.Robot.from_urdf(robot_urdf())
    with pytest.raises(ValueError, match="UR-shaped"):
        irb.ik(irb.forward_kinematics(np.zeros(6)), 0, kind="ur")
    with pytest.raises(ValueError, match="ortho-parallel"):
        ur.ik(pose, 0, kind="opw")
    with pytest.raises(ValueError, match="numeric"):
        ur.ik(pose, 0, kind="ur", seed=q)
    with pytest.raises(ValueError, match="expected"):
        ur.ik(pose, 0, kind="dls")


def ur_config_name(robot, pose, q):
    """The name of the configuration whose solution is q."""
    names = [
        f"{s}-{e}-{w}"
        for s in ("front", "back")
        for e in ("up", "down")
        for w in ("noflip", "flip")
    ]
    for c, name in enumerate(names):
        sol = robot.ik(pose, c, reference=q, kind="ur")
        if sol is not None and np.abs(sol - q).max() < 1e-8:
            assert np.array_equal(robot.ik(pose, name, reference=q, kind="ur"), sol)
            return name
    raise AssertionError("no configuration reproduces q")


def test_numeric_ik_of_the_panda_from_a_seed():
    from conftest import ROOT

    panda = tomp.Robot.from_urdf(ROOT / "fixtures" / "robots" / "franka_panda_dh.urdf")
    assert panda.nv == 7
    lo, hi = panda.lower, panda.upper
    q = lo + (hi - lo) * np.array([0.55, 0.6, 0.45, 0.3, 0.5, 0.6, 0.4])
    pose = panda.forward_kinematics(q)
    seed = np.clip(q + 0.15, lo, hi)
    sol = panda.ik(pose, kind="numeric", seed=seed)
    assert sol is not None and sol.shape == (7,)
    assert pose_error(panda.forward_kinematics(sol), pose) < 1e-9
    assert np.all(sol >= lo) and np.all(sol <= hi)
    # Holding the redundancy joint at its seed value: a 6-joint problem.
    seed[2] = q[2]
    held = panda.ik(pose, kind="numeric", seed=seed, hold=[panda.joint_names[2]])
    assert held is not None
    assert held[2] == seed[2]
    assert pose_error(panda.forward_kinematics(held), pose) < 1e-9
    # Out of reach: None, not an exception.
    far = pose.copy()
    far[:3, 3] = [3.0, 0.0, 0.0]
    assert panda.ik(far, kind="numeric", seed=seed) is None
    with pytest.raises(ValueError, match="seed"):
        panda.ik(pose, kind="numeric")
    with pytest.raises(ValueError, match="seed"):
        panda.ik(pose, kind="numeric", seed=seed[:6])
    with pytest.raises(ValueError, match="configuration"):
        panda.ik(pose, 0, kind="numeric", seed=seed)
    with pytest.raises(ValueError, match="not a joint"):
        panda.ik(pose, kind="numeric", seed=seed, hold=["elbow"])
    with pytest.raises(ValueError, match="position_tolerance"):
        panda.ik(pose, kind="numeric", seed=seed, position_tolerance=0.0)
    # The IRB 1100 numerically from a perturbed solution: the analytic answer.
    irb = tomp.Robot.from_urdf(robot_urdf())
    q6 = np.array([0.3, 0.2, -0.4, 0.5, 0.6, -0.7])
    p6 = irb.forward_kinematics(q6)
    num = irb.ik(p6, kind="numeric", seed=q6 + 0.05)
    np.testing.assert_allclose(num, irb.ik(p6, "front-up-noflip"), rtol=0, atol=1e-8)
