"""Planner.plan from a moving start: the optimal planner answers it from that state; refused starts
raise ValueError naming the joint; a start at rest through the new arguments is the old plan."""

from __future__ import annotations

import numpy as np
import pytest
import tomp
from conftest import ROOT

MODEL = ROOT / "crates" / "planner" / "tests" / "data" / "irb1100_standin.tomp"
Q_START = np.array([-0.6, 0.2, 0.1, 0.0, 0.5, 0.0])
Q_GOAL = np.array([0.6, 0.4, -0.1, 0.3, 0.3, 0.5])
QD = np.array([2.4, 1.9, -1.5, 2.9, -2.2, 3.9])
QDD = np.array([4.0, -1.5, 1.3, -0.75, 0.8, -0.5])


@pytest.fixture(scope="module")
def standin():
    return tomp.Planner.load(MODEL)


def test_a_moving_start_is_planned_from_its_state(standin):
    out = standin.plan(Q_START, Q_GOAL, 2.0, qd_start=QD, qdd_start=QDD)
    assert out.source == "optimal"
    assert out.fallback_reason == "moving start: the model plans from rest"
    tr = out.trajectory
    np.testing.assert_allclose(tr.q[0], Q_START, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr.qd[0], QD, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr.qdd[0], QDD, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr.q[-1], Q_GOAL, rtol=0, atol=1e-4)
    assert np.all(np.abs(tr.qd) <= standin.velocity_limits * (1 + 1e-12))
    assert out.peak_torque_utilization <= 1.05 + 1e-9
    # Only a velocity: the acceleration is zero.
    out = standin.plan(Q_START, Q_GOAL, 2.0, qd_start=QD)
    np.testing.assert_allclose(out.trajectory.qd[0], QD, rtol=0, atol=1e-9)
    assert np.all(out.trajectory.qdd[0] == 0.0)


def test_a_start_at_rest_through_the_new_arguments_is_the_old_plan(standin):
    old = standin.plan(Q_START, Q_GOAL, 2.0)
    new = standin.plan(Q_START, Q_GOAL, 2.0, qd_start=np.zeros(6), qdd_start=np.zeros(6))
    assert new.source == old.source == "learned"
    assert new.duration == old.duration
    assert np.array_equal(new.trajectory.q, old.trajectory.q)
    assert np.array_equal(new.trajectory.qd, old.trajectory.qd)


def test_refused_starts_raise_value_error_naming_the_joint(standin):
    over = np.zeros(6)
    over[2] = -1.01 * standin.velocity_limits[2]
    with pytest.raises(ValueError, match="joint 2.*velocity limit"):
        standin.plan(Q_START, Q_GOAL, 2.0, qd_start=over)
    near = Q_START.copy()
    near[0] = 4.0
    toward = np.zeros(6)
    toward[0] = 0.9 * standin.velocity_limits[0]
    with pytest.raises(ValueError, match="joint 0.*cannot stop"):
        standin.plan(near, Q_GOAL, 2.0, qd_start=toward)
    with pytest.raises(ValueError, match="qd_start has length 2"):
        standin.plan(Q_START, Q_GOAL, 2.0, qd_start=[1.0, 2.0])
