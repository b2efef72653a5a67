"""tomp.dmp3: encode / decode without a robot."""

from __future__ import annotations

import numpy as np
import pytest
import tomp


def quintic(t, a, b):
    s = t / t[-1]
    return a + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, b - a)


def test_round_trip():
    t = np.arange(0, 126) * 0.004
    a, b = np.array([0.0, 1.0, -0.5]), np.array([0.8, 0.2, 0.4])
    q = quintic(t, a, b)
    prim = tomp.dmp3.encode(t, q)
    assert prim.n_joints == prim.dof == 3 and prim.n_basis == 30
    assert prim.weights.shape == (3, 30)
    assert prim.duration == t[-1]
    assert np.array_equal(prim.y_init, a) and np.array_equal(prim.goal, q[-1])
    out = tomp.dmp3.decode(prim, dt=0.004)
    assert out.q.shape == q.shape
    assert np.abs(out.q - q).max() < 1e-3
    np.testing.assert_allclose(out.q[-1], q[-1], rtol=0, atol=1e-9)
    # Slowing down by tau: the same path, tau times longer, velocities / tau.
    slow = tomp.dmp3.decode(prim, dt=0.004 * 1.25, tau=1.25)
    assert slow.duration == pytest.approx(1.25 * t[-1], rel=1e-12)
    np.testing.assert_allclose(slow.q, out.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(slow.qd, out.qd / 1.25, rtol=0, atol=1e-9)
    # The regression output vector and back.
    y = prim.output_vector()
    assert y.shape == (3 * 30 + 1,) and y[-1] == prim.duration
    back = tomp.dmp3.Primitive.from_output_vector(y, prim.y_init, prim.goal, 30)
    assert np.array_equal(back.weights, prim.weights)
    again = tomp.dmp3.Primitive(prim.duration, prim.y_init, prim.goal, prim.weights)
    assert np.array_equal(tomp.dmp3.decode(again).q, out.q)


def test_a_decoded_motion_is_a_trajectory():
    # One class for every trajectory: the decoded one reads like a plan's (dof, dt, at_time).
    t = np.arange(0, 126) * 0.004
    q = quintic(t, np.array([0.0, 1.0, -0.5]), np.array([0.8, 0.2, 0.4]))
    out = tomp.dmp3.decode(tomp.dmp3.encode(t, q), dt=0.002)
    assert isinstance(out, tomp.Trajectory) and tomp.dmp3.DecodedTrajectory is tomp.Trajectory
    assert out.dof == 3 and out.dt == 0.002 and len(out) == out.times.shape[0]
    assert out.q is out.q and not out.jerk.flags.writeable
    assert repr(out).startswith(f"Trajectory(samples={len(out)}, dof=3, ")
    qa, qda, qdda = out.at_time(out.times)
    np.testing.assert_allclose(qa, out.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qda, out.qd, rtol=0, atol=1e-9)
    np.testing.assert_allclose(qdda, out.qdd, rtol=0, atol=1e-7)
    assert out.at_time(0.5 * (out.times[3] + out.times[4]))[0].shape == (3,)
    # What only a plan has.
    for name in ["tau", "joint_names"]:
        with pytest.raises(ValueError, match="only a planned trajectory"):
            getattr(out, name)
    with pytest.raises(ValueError, match="only a planned trajectory"):
        out.resample(500.0)
    with pytest.raises(ValueError, match="only a planned trajectory"):
        out.to_follow_joint_trajectory()


def test_codec_settings():
    t = np.arange(0, 100) * 0.005
    q = quintic(t, np.zeros(2), np.ones(2))
    dmp = tomp.dmp3.Dmp({"n_basis": 12, "fit": {"ridge": 1e-9}})
    assert dmp.n_basis == 12 and dmp.settings["fit"]["ridge"] == 1e-9
    prim = dmp.encode(t, q)
    assert prim.weights.shape == (2, 12)
    assert np.array_equal(dmp.decode(prim).q, tomp.dmp3.decode(prim, settings={"n_basis": 12, "fit": {"ridge": 1e-9}}).q)
    with pytest.raises(ValueError, match="12 basis functions"):
        tomp.dmp3.decode(prim)  # default codec has 30


def test_errors():
    t = np.arange(0, 50) * 0.01
    q = quintic(t, np.zeros(2), np.ones(2))
    with pytest.raises(ValueError, match="unknown setting `n_basiss`"):
        tomp.dmp3.Dmp({"n_basiss": 3})
    with pytest.raises(ValueError, match="n_basis"):
        tomp.dmp3.Dmp({"n_basis": 1})
    with pytest.raises(ValueError, match="len\\(times\\)"):
        tomp.dmp3.encode(t[:-1], q)
    bad_t = t.copy()
    bad_t[5] = bad_t[4]
    with pytest.raises(ValueError, match="increase strictly"):
        tomp.dmp3.encode(bad_t, q)
    qn = q.copy()
    qn[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite value in q"):
        tomp.dmp3.encode(t, qn)
    with pytest.raises(ValueError, match="duration"):
        tomp.dmp3.Primitive(0.0, [0.0], [1.0], np.zeros((1, 30)))
    with pytest.raises(ValueError, match="rows"):
        tomp.dmp3.Primitive(1.0, [0.0, 0.0], [1.0, 1.0], np.zeros((1, 30)))
    prim = tomp.dmp3.encode(t, q)
    with pytest.raises(ValueError, match="dt"):
        tomp.dmp3.decode(prim, dt=-1.0)
